-- Must fail: a misspelt summary field, named with a did-you-mean.
local s = dofile("_short.lua").conventional("unknown_field")
s.expect = { fuel_energy = { max = 1e9 } }
return s
