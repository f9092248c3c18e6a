// Closed choices a scene names by string (a lattice, a viscosity switch):
// each is an enum whose values a names() list spells, in order. The string
// is looked up once, when the scene is read; the code then holds the enum.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace sph {

// Throws std::invalid_argument naming `what` and the known names.
template <class Enum>
Enum choice_from_name(const std::vector<std::string>& names, const std::string& name,
                      const char* what) {
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return static_cast<Enum>(k);
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument(std::string("unknown ") + what + " '" + name + "' (known: " + known +
                              ")");
}

}  // namespace sph
