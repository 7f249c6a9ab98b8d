// The bundled replay page (cmake/bundle_replay.cmake writes it at build time; its path is
// AMFCE_REPLAY_BUNDLE), linked into the program so that `amfce view` needs no installed file.
#include <string_view>

#include "amfce/viz/replay.hpp"

#ifndef AMFCE_REPLAY_BUNDLE
#error "AMFCE_REPLAY_BUNDLE must name the bundled replay page"
#endif

// The page's bytes, between two symbols, in the read-only data section.
__asm__(".section .rodata\n"
        ".global amfce_replay_bundle_begin\n"
        ".global amfce_replay_bundle_end\n"
        ".balign 16\n"
        "amfce_replay_bundle_begin:\n"
        ".incbin \"" AMFCE_REPLAY_BUNDLE "\"\n"
        "amfce_replay_bundle_end:\n"
        ".byte 0\n"
        ".previous\n");

extern "C" const char amfce_replay_bundle_begin[];
extern "C" const char amfce_replay_bundle_end[];

namespace amfce::viz {

std::string_view replayTemplate() {
  return std::string_view(amfce_replay_bundle_begin,
                          static_cast<std::size_t>(amfce_replay_bundle_end - amfce_replay_bundle_begin));
}

}  // namespace amfce::viz
