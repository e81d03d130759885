-- the sweep stops before anything runs only for a name that does not exist (by its status),
-- never because an error's text reads like one: here the scenario's own error quotes
-- "unknown field '" and "cannot open"; its points fail with it, in their rows, exit 1
-- command: sweep
-- args: --out - --quiet -j 1
-- expect-exit: 1
-- expect-regex: ^1,_says_unknown_field,0.1,strategy,,.*unknown field 'x' in my own lookup table
-- expect-regex: ^2,_says_unknown_field,0.05,strategy,,.*unknown field 'x' in my own lookup table
return {
    scenarios = { "_says_unknown_field.lua" },
    factors = { { path = "tank.volume", levels = { 0.1, 0.05 } } },
    outputs = { "fuel_energy_J" },
}
