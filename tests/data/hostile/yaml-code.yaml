scenario: os:abort
