-- A trusted script may set a finaliser; one that never returns runs when the state closes,
-- where no hook reaches it.  The close runs under the budget (issue 11 item 1): past it the
-- watchdog ends the process with a message instead of a hang (without the close budget this
-- case hangs until the corpus runner's wall-time limit).
-- command: lua
-- args: --trust --time-budget 0.2
-- expect-exit: 1
-- expect-message: exceeded its time budget of 0.2 s of CPU time and is stuck inside a finaliser (__gc)
setmetatable({}, { __gc = function() while true do end end })
print("script done")
