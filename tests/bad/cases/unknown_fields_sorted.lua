-- four unknown fields: the first in sorted order is named, whatever the hash seed (issue 12 item 9)
-- expect-exit: 1
-- expect-message: unknown field 'vehicle.alpha'
local s = dofile("_base.lua")
s.vehicle.zulu, s.vehicle.mike, s.vehicle.alpha, s.vehicle.kilo = 1, 2, 3, 4
return s
