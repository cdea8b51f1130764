#include "clutterfly/model/require.h"

#include <sstream>
#include <stdexcept>

namespace clutterfly::model {

void Require(bool ok, std::string_view field, double value, std::string_view expected) {
  if (ok) return;
  std::ostringstream msg;
  msg << field << " = " << value << ": expected " << expected;
  throw std::invalid_argument(msg.str());
}

void FieldCheck::operator()(bool ok, std::string_view field, double value,
                            std::string_view expected) const {
  if (ok) return;
  Require(false, owner_ + std::string(field), value, expected);
}

}  // namespace clutterfly::model
