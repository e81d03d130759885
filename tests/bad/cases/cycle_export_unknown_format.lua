-- cycle-info --export with a format it does not write
-- command: cycle-info
-- args: --export matlab out.mat
-- expect-exit: 2
-- expect-message: --export: unknown format 'matlab' (allowed: airhybrid, fastsim, fastsim-legacy, vecto, sumo)
return dofile("_base.lua")
