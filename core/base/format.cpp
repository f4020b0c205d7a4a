#include "core/base/format.h"

#include <iomanip>

namespace nrlab::detail {

void apply_spec(std::ostream& os, std::string_view spec) {
  size_t i = 0;
  // Alignment.
  if (i < spec.size() && (spec[i] == '<' || spec[i] == '>')) {
    os << (spec[i] == '<' ? std::left : std::right);
    ++i;
  }
  // Zero padding.
  if (i < spec.size() && spec[i] == '0') {
    os << std::setfill('0') << std::internal;
    ++i;
  }
  // Width.
  int width = 0;
  while (i < spec.size() && spec[i] >= '0' && spec[i] <= '9')
    width = width * 10 + (spec[i++] - '0');
  if (width > 0) os << std::setw(width);
  // Precision.
  if (i < spec.size() && spec[i] == '.') {
    ++i;
    int precision = 0;
    while (i < spec.size() && spec[i] >= '0' && spec[i] <= '9')
      precision = precision * 10 + (spec[i++] - '0');
    os << std::setprecision(precision);
  }
  // Presentation type.
  if (i < spec.size()) {
    switch (spec[i]) {
      case 'f':
      case '%':
        os << std::fixed;
        break;
      case 'e':
        os << std::scientific;
        break;
      case 'g':
        os << std::defaultfloat;
        break;
      case 'x':
        os << std::hex;
        break;
      default:
        break;
    }
  }
}

std::string format_erased(std::string_view fmt, const ErasedArg* args, size_t n_args) {
  std::ostringstream os;
  size_t next_arg = 0;
  for (size_t i = 0; i < fmt.size(); ++i) {
    char c = fmt[i];
    if (c == '{' && i + 1 < fmt.size() && fmt[i + 1] == '{') {
      os << '{';
      ++i;
    } else if (c == '}' && i + 1 < fmt.size() && fmt[i + 1] == '}') {
      os << '}';
      ++i;
    } else if (c == '{') {
      size_t close = fmt.find('}', i);
      if (close == std::string_view::npos) {
        os << fmt.substr(i);
        break;
      }
      std::string_view inner = fmt.substr(i + 1, close - i - 1);
      std::string_view spec =
          inner.empty() || inner[0] != ':' ? std::string_view() : inner.substr(1);
      if (next_arg < n_args) {
        args[next_arg].writer(os, spec, args[next_arg].value);
        ++next_arg;
      } else {
        os << "{?}";
      }
      i = close;
    } else {
      os << c;
    }
  }
  if (next_arg < n_args) os << " [+" << (n_args - next_arg) << " args]";
  return os.str();
}

}  // namespace nrlab::detail
