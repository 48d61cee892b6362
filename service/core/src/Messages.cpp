#include <punctual/core/Messages.hpp>

namespace punctual {

const char* to_string(Leg leg) {
  switch (leg) {
    case Leg::Outbound: return "outbound";
    case Leg::AtGoal: return "at_goal";
    case Leg::Return: return "return";
    case Leg::Done: return "done";
  }
  return "invalid";
}

}  // namespace punctual
