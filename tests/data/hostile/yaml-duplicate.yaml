scenario: fire-2
trials: 2
trials: 3
