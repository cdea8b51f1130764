#pragma once
/** @file
Whole-file reads and atomic writes: every file clutterfly writes appears complete or not at all,
so a failure (a bad value found half way, a full disk, a killed process) never leaves a partial
file that looks like a finished one. */

#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace clutterfly::io {

/** A file could not be read or written (missing, unreadable, unwritable folder, disk full).
The message names the path and the system's reason. */
class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/** Writes `contents` to `path`: first to a fresh temporary file in the same folder (so the final
rename stays on one file system and is atomic), flushed to disk, then renamed over `path`.
If any step fails the temporary file is removed and an existing `path` is left as it was.
@throws FileError naming `path` and the reason. */
void WriteFileAtomically(const std::string& path, std::string_view contents);

/** As WriteFileAtomically(), for writers that must open the file themselves (LCM's LogFile):
`write(temp_path)` creates and fills the temporary file; when it returns normally the file is
renamed to `path`. If `write` throws, the temporary file is removed and the exception
propagates unchanged; `path` is untouched.
@throws FileError if the temporary file cannot be created or renamed. */
void WriteFileAtomicallyWith(const std::string& path,
                             const std::function<void(const std::string& temp_path)>& write);

/** The whole file as bytes. @throws FileError naming `path` if it cannot be opened or read
(a folder, a missing file). */
std::string ReadFile(const std::string& path);

}  // namespace clutterfly::io
