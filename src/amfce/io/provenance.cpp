// The build's identity, compiled into the library so that every result it writes names it
// (metrics.json's and summary.json's "amfce" object, config.yaml's first line), whether the run
// was made by the amfce program or by a user's program linking the library.
#include "amfce/io/results.hpp"

#ifndef AMFCE_VERSION
#error "AMFCE_VERSION, AMFCE_COMMIT and AMFCE_BUILD_TYPE are set by CMakeLists.txt for this file"
#endif

namespace amfce {

Provenance buildProvenance() { return Provenance{AMFCE_VERSION, AMFCE_COMMIT, AMFCE_BUILD_TYPE}; }

std::string versionLine() {
  const Provenance p = buildProvenance();
  return "amfce " + p.version + " (commit " + p.commit + ", " + (p.build_type.empty() ? "unknown" : p.build_type) +
         " build)";
}

}  // namespace amfce
