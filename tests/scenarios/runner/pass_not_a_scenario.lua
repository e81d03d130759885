-- Returns a function, not a scenario: `airhybrid test` ignores it (--verbose says so).
return function() return 42 end
