// What configuration reports: every Params struct's `validate()` returns the first bad field (its dotted path)
// and a message that names the allowed range.
#pragma once

#include <optional>
#include <string>

namespace quadform {

/// What is wrong with a configuration: the dotted path of the field and a message that names the allowed range.
struct ParamError {
  std::string field;    ///< dotted path, e.g. "outer.beta_01" (callers prefix their own section)
  std::string message;  ///< e.g. "= -1 is out of range: allowed (0, inf)"

  std::string what() const { return field + " " + message; }
};

using Validation = std::optional<ParamError>;

}  // namespace quadform
