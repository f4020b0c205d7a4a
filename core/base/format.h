// A small `{}` formatter (GCC 12 has no std::format). Supports "{}" and specs of the form
// "{:[<|>][0][width][.precision][f|e|g|d|x|%]}"; "{{" and "}}" are literal braces. Any type with
// an `operator<<` or a `to_string()` member can be formatted.
#pragma once

#include <concepts>
#include <sstream>
#include <string>
#include <string_view>

namespace nrlab {

namespace detail {

template <class T>
concept HasToStringMember = requires(const T& t) {
  { t.to_string() } -> std::convertible_to<std::string>;
};

template <class T>
concept Streamable = requires(std::ostream& os, const T& t) {
  os << t;
};

/// Writes one argument according to a parsed spec (the part after ':' inside braces).
void apply_spec(std::ostream& os, std::string_view spec);

template <class T>
void write_arg(std::ostream& os, std::string_view spec, const T& value) {
  std::ostringstream tmp;
  apply_spec(tmp, spec);
  bool percent = !spec.empty() && spec.back() == '%';
  if constexpr (std::is_same_v<T, bool>) {
    tmp << (value ? "true" : "false");
  } else if constexpr (HasToStringMember<T>) {
    tmp << value.to_string();
  } else if constexpr (std::is_arithmetic_v<T>) {
    if (percent)
      tmp << static_cast<double>(value) * 100.0 << '%';
    else if constexpr (sizeof(T) == 1)
      tmp << static_cast<int>(value);
    else
      tmp << value;
  } else {
    static_assert(Streamable<T>, "nrlab::format: argument type cannot be printed");
    tmp << value;
  }
  os << tmp.str();
}

using ArgWriter = void (*)(std::ostream&, std::string_view, const void*);

template <class T>
void write_erased(std::ostream& os, std::string_view spec, const void* p) {
  write_arg(os, spec, *static_cast<const T*>(p));
}

struct ErasedArg {
  const void* value;
  ArgWriter writer;
};

std::string format_erased(std::string_view fmt, const ErasedArg* args, size_t n_args);

}  // namespace detail

/// format("{} rays in {:.2f} s", n, t). Extra or missing arguments are reported in the output
/// ("{?}" / "[+N args]") rather than thrown, so a logging call can never crash a run.
template <class... Args>
std::string format(std::string_view fmt, const Args&... args) {
  if constexpr (sizeof...(Args) == 0) {
    return detail::format_erased(fmt, nullptr, 0);
  } else {
    const detail::ErasedArg erased[] = {{&args, &detail::write_erased<Args>}...};
    return detail::format_erased(fmt, erased, sizeof...(Args));
  }
}

/// Concatenates the printed forms of all arguments.
template <class... Args>
std::string str_cat(const Args&... args) {
  std::ostringstream os;
  (detail::write_arg(os, {}, args), ...);
  return os.str();
}

}  // namespace nrlab
