-- misspelt nested
-- expect-exit: 1
-- expect-message: misspelt_nested.lua:6: unknown field 'vehicle.mas' (did you mean 'mass'?)
local s = dofile("_base.lua")
s.vehicle = {
    mas = 800, rolling_coefficient = 0.00863, frontal_area = 2.06,
    drag_coefficient = 0.312, air_density = 1.293, wheel_radius = 0.282,
    gear_ratios = { 13.45, 7.57, 5.01, 3.77, 2.84 }, driveline_efficiency = 0.8,
}
return s
