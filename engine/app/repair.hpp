#pragma once
// `shearcell repair DIR`: a run file damaged at its end (cut short, or a table unreadable past some
// row) is rebuilt from what survives, back to the newest checkpoint whose rows it still holds, so
// that `shearcell resume DIR` recomputes the rest bit for bit. Nothing is deleted: the damaged file
// is kept as run.h5.damaged-K and the checkpoints after the one repaired to as
// ckpt-N.h5.after-repair (docs/reliability.md).
#include <iosfwd>
#include <string>

namespace shearcell {

// Exit status 0 repaired (or nothing to repair), 4 when no checkpoint can be repaired back to.
int command_repair(const std::string& dir, std::ostream& out);

}  // namespace shearcell
