// PCL prints its own diagnostics to stderr ("[pcl::...] Sample points too similar"). objrec reports problems
// itself, once and with context, so the core silences PCL's console the first time it uses PCL.
#pragma once

#include <pcl/console/print.h>

namespace objrec {

inline void silencePcl() {
  static const bool done = [] {
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    return true;
  }();
  (void)done;
}

}  // namespace objrec
