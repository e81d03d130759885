-- running a command
-- expect-exit: 1
-- expect-message: os_execute.lua:5: os.execute is refused in the sandbox: only os.clock, os.time, os.date and os.difftime are available (--trust lifts it)
-- os.execute
os.execute("touch /tmp/airhybrid_pwned")
