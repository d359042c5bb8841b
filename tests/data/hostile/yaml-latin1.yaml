scenario: fire-2
# café
