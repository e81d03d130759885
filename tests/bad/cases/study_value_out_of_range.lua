-- one value out of the field's range: that point fails with the field's own message, the
-- others run (exit 1: a point failed)
-- command: sweep
-- args: --out - --quiet -j 2
-- expect-exit: 1
-- expect-message: 2,_base,-0.01,strategy,,--set tank.volume=-0.01: tank.volume = -0.01 m^3 is not allowed: a plausible value lies between 0.0001 and 10 m^3
-- expect-regex: ^3,_base,0.08,strategy,[0-9.e+]+,ok$
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume", levels = { 0.05, -0.01, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
