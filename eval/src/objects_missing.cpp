// Stand-in for part 13 (objects.cpp) when the grasp demonstrator (app/) is not built.
#include <stdexcept>

#include "experiments.hpp"

#ifndef SIFTSERVO_HAVE_OBJECTS
namespace siftservo::eval {
std::string experiment_objects(const RunContext&) {
  throw std::runtime_error("part 'objects' needs the grasp demonstrator (app/), which this build does not have");
}
std::string experiment_moving(const RunContext&) {
  throw std::runtime_error("part 'moving' needs the grasp demonstrator (demo/), which this build does not have");
}
std::string experiment_clutter(const RunContext&) {
  throw std::runtime_error("part 'clutter' needs the grasp demonstrator (demo/), which this build does not have");
}
}  // namespace siftservo::eval
#endif
