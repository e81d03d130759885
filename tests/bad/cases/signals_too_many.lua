-- --signals names more signals than the figure has panels: refused before any run.
-- args: --report signals_too_many_report --signals a,b,c,d
-- expect-exit: 2
-- expect-message: airhybrid run: --signals 'a,b,c,d': at most 3 signals (one panel each)
return dofile("_base.lua")
