-- The same cooling tank, nothing here reading its corrected fuel energy but conventional.lua's
-- compare entry, which makes the runner correct it in this run.  The print shows each load:
-- the run, and the correction's two reruns.
print("loaded plain.lua")
local s = dofile("_cars.lua").cooling("plain")
s.expect = { tank_energy_change_J = { -125e3, rel = 1e-9 } }
return s
