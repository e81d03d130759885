-- a factor's name that is not UTF-8 (a Latin-1 byte): refused at load, before any point runs
-- (it would reach the study report's axis labels, which PLplot refuses, after every point ran)
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: name must be a name of 1 to 63 bytes of UTF-8 text without commas, quotes or line breaks
return {
    scenarios = { "_base.lua" },
    factors = {
        { path = "tank.volume", name = "Volumen \255", levels = { 0.05, 0.08 } },
    },
    outputs = { "fuel_energy_J" },
}
