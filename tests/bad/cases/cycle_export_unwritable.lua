-- cycle-info --export into a directory that does not exist: refused, nothing written
-- command: cycle-info
-- args: --export vecto no_such_dir/out.vdri
-- expect-exit: 2
-- expect-message: airhybrid cycle-info: --export vecto no_such_dir/out.vdri: cannot write 'no_such_dir/out.vdri'
return dofile("_base.lua")
