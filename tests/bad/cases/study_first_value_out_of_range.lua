-- the first point's value is out of the field's range: the load-time check of the factor
-- paths (which applies the first point's values) leaves it to that point's row, the others
-- run (exit 1: a point failed); only a name that names nothing stops the study
-- command: sweep
-- args: --out - --quiet -j 1
-- expect-exit: 1
-- expect-message: 1,_base,-0.01,strategy,,--set tank.volume=-0.01: tank.volume = -0.01 m^3 is not allowed: a plausible value lies between 0.0001 and 10 m^3
-- expect-regex: ^2,_base,0.08,strategy,[0-9.e+]+,ok$
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume", levels = { -0.01, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
