-- optimize: a charge-sustaining end the tank cannot reach: a hot tank cools through its wall
-- and no mode allowed can charge it (the full state: wall heat transfer)
-- command: optimize
-- args: --dt 1 --modes off,idle,cutoff,conventional --temperature-grid 5 --grid 21
-- expect-exit: 1
-- expect-message: the end constraint (--end charge-sustaining: the tank at at least 2 MPa at t = 40.000 s) cannot be met from tank.pressure = 2 MPa
local s = dofile("_base.lua")
s.tank.temperature = 400
s.tank.wall_conductance = 20
return s
