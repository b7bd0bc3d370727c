#pragma once
// Output files, written whole or not at all. Every file gjp writes goes to a
// temporary file beside its target first and is renamed into place once
// complete, so an error never leaves a half-written result. A signal that
// ends the program (Ctrl-C, mpirun's SIGTERM when another rank fails) would
// still leave the temporary file behind; the functions below take care of
// that. (Images and volumes: image_io.h; mapped .raw outputs: mapped_file.h.)
#include <string>

namespace gjp {

// Writes `text` to `path` that way; Error naming the file on failure.
void write_text_file(const std::string &path, const std::string &text);

// Deletes the temporary files of the writes now in progress. Safe to call
// from a signal handler (it only unlinks), for programs with handlers of
// their own.
void remove_unfinished_files() noexcept;

// For command-line programs: on SIGINT, SIGTERM, SIGHUP and SIGPIPE (a run
// piped into `head`, which has exited) the temporary
// files are removed and the signal then ends the program as it would have;
// SIGXFSZ (a write past the file-size limit) is ignored, so that the write
// fails with an error naming the file instead of killing the program.
void remove_unfinished_files_on_signals();

}  // namespace gjp
