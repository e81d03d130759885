-- Compared with by conventional.lua, never run as a test (a helper): its summary-only run.
return dofile("_cars.lua").cooling("_cooling")
