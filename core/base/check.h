// Invariant checks that print both operands (pbrt-v4's CHECK_EQ family in one macro):
//   NR_CHECK(n_rays, <=, capacity);   ->  "core/x.cpp:12: check failed: n_rays <= capacity
//                                          (n_rays = 70, capacity = 64)"
// A failed check throws InternalError (exit code 1): it is a bug in nrlab, never the user's fault.
// NR_DCHECK is compiled out of Release builds and meant for hot loops.
#pragma once

#include <string>

#include "core/base/error.h"
#include "core/base/format.h"

namespace nrlab::detail {

[[noreturn]] void check_failed(const char* file, int line, const char* expression,
                               const std::string& values);

template <class T>
std::string check_operand(const T& v) {
  if constexpr (Streamable<T> || HasToStringMember<T> || std::is_arithmetic_v<T>) {
    return format("{}", v);
  } else {
    return "<unprintable>";
  }
}

/// The failure of NR_CHECK(a, op, b), out of line and cold: the caller's code keeps only the
/// comparison and a call, not the formatting of both operands (which made small hot
/// functions too big to inline).
template <class A, class B>
[[noreturn, gnu::cold, gnu::noinline]] void check_op_failed(const char* file, int line,
                                                           const char* expression,
                                                           const char* a_name, const A& a,
                                                           const char* b_name, const B& b) {
  check_failed(file, line, expression,
               std::string("(") + a_name + " = " + check_operand(a) + ", " + b_name + " = " +
                   check_operand(b) + ")");
}

}  // namespace nrlab::detail

#define NR_CHECK(a, op, b)                                                                       \
  do {                                                                                           \
    const auto& nr_check_a_ = (a);                                                               \
    const auto& nr_check_b_ = (b);                                                               \
    if (!(nr_check_a_ op nr_check_b_)) [[unlikely]]                                              \
      ::nrlab::detail::check_op_failed(__FILE__, __LINE__, #a " " #op " " #b, #a, nr_check_a_,   \
                                       #b, nr_check_b_);                                         \
  } while (false)

/// A boolean invariant with an explanatory message (formatted lazily).
#define NR_CHECK_MSG(cond, ...)                                                               \
  do {                                                                                        \
    if (!(cond)) [[unlikely]]                                                                 \
      ::nrlab::detail::check_failed(__FILE__, __LINE__, #cond, ::nrlab::format(__VA_ARGS__)); \
  } while (false)

#ifdef NDEBUG
#define NR_DCHECK(a, op, b) \
  do {                      \
  } while (false)
#else
#define NR_DCHECK(a, op, b) NR_CHECK(a, op, b)
#endif
