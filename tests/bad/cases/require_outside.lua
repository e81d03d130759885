-- require of a path outside the tree
-- expect-exit: 1
-- expect-message: module name '..secret' is refused
require "..secret"
