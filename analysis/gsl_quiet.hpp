#pragma once
// GSL's default error handler aborts the process (e.g. on an underflow inside a special
// function during a parameter scan). Inside a GslQuiet scope errors are returned, not fatal; the
// callers check results themselves.
#include <gsl/gsl_errno.h>

namespace shearcell::analysis {

class GslQuiet {
 public:
  GslQuiet() : old_(gsl_set_error_handler_off()) {}
  ~GslQuiet() { gsl_set_error_handler(old_); }
  GslQuiet(const GslQuiet&) = delete;
  GslQuiet& operator=(const GslQuiet&) = delete;

 private:
  gsl_error_handler_t* old_;
};

}  // namespace shearcell::analysis
