#include "amfce/sim/log_columns.hpp"

#include <cstring>

namespace amfce {

const std::array<const char*, kLogColumns>& logColumns() {
  static const std::array<const char*, kLogColumns> names = [] {
    std::array<const char*, kLogColumns> n{};
    for (int i = 0; i < kLogColumns; ++i) n[i] = kLogTable[i].name;
    return n;
  }();
  return names;
}

int logColumnIndex(const char* name) {
  for (int i = 0; i < kLogColumns; ++i)
    if (std::strcmp(kLogTable[i].name, name) == 0) return i;
  return -1;
}

void fillLogRow(LogRow& r, const LogInputs& in) {
  for (int i = 0; i < kLogColumns; ++i) r[i] = kLogTable[i].value(in);
}

}  // namespace amfce
