-- airhybrid lua: os.exit
-- command: lua
-- expect-exit: 1
-- expect-message: os.exit is refused in the sandbox
os.exit(0)
