#pragma once
// Writing result and data files so that a reader never sees half of one: the text goes to a
// temporary file beside the target, is flushed to disk, then renamed over it.

#include <filesystem>
#include <string>

namespace merge {

/// Writes `text` to `file` atomically (FILE.tmp in the same folder, fsync, rename). The folder
/// must exist. Throws std::runtime_error naming the file when it cannot be written.
void WriteFileAtomically(const std::filesystem::path& file, const std::string& text);

}  // namespace merge
