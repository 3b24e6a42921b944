#pragma once
// Errors that reach the user: one line naming the object, the bad value and what was expected.
#include <stdexcept>
#include <string>

namespace shearcell {

// Bad user input (configuration, command line, input file). Exit status 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The simulation cannot go on (inelastic collapse, lost particle, numerical breakdown). Exit status 3.
struct SimulationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An input or output file could not be read or written. Exit status 4.
struct FileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A state to continue from that no run could have produced (a particle outside the engine's grid,
// a glued sphere larger than any the configuration draws): the engine refuses it; whoever read it
// from a file names the file (a FileError, exit status 4).
struct StateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace shearcell
