#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace regnet {

// The error every module throws for bad input or a violated precondition. The
// message names the file / pair / dataset and what was expected; the CLI turns
// it into one line on stderr and a non-zero exit.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {

class ErrorStream {
 public:
  template <typename T>
  ErrorStream& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }
  std::string str() const { return stream_.str(); }

 private:
  std::ostringstream stream_;
};

struct ErrorThrower {
  [[noreturn]] void operator&(const ErrorStream& stream) const {
    throw Error(stream.str());
  }
};

}  // namespace internal
}  // namespace regnet

// REGNET_CHECK(cond) << "what was expected"; throws regnet::Error when cond
// fails.
#define REGNET_CHECK(cond) \
  if (cond) {              \
  } else                   \
    ::regnet::internal::ErrorThrower() & ::regnet::internal::ErrorStream()

// REGNET_THROW() << "message"; always throws regnet::Error.
#define REGNET_THROW() \
  ::regnet::internal::ErrorThrower() & ::regnet::internal::ErrorStream()
