-- set entries are checked together: the first alone fails (an initial pressure of 3 MPa above
-- the preset's 2.512 MPa maximum), the second mends it, so no entry is to blame; the first
-- point's own bad value fails only its row, the other point runs (exit 1)
-- command: sweep
-- args: --out - --quiet -j 1
-- expect-exit: 1
-- expect-message: 1,_base,-0.01,strategy,,--set tank.volume=-0.01: tank.volume = -0.01 m^3 is not allowed
-- expect-regex: ^2,_base,0.08,strategy,[0-9.e+]+,ok$
-- expect-absent: set[1]
return {
    scenarios = { "_base.lua" },
    set = { "tank.pressure=3e6", "tank.max_pressure=4e6" },
    factors = { { path = "tank.volume", levels = { -0.01, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
