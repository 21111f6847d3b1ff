#pragma once
// The scene-file reference (docs/scene.md), generated from the parser's own key reader
// (core/scene.hpp describe_scene): every key's type, unit, default, range and purpose.
#include <string>

namespace cairn::cli {

inline constexpr const char* scene_reference_command = "build/release/cli/cairn docs scene > docs/scene.md";

std::string scene_reference_markdown();

}  // namespace cairn::cli
