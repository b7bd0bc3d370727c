// Output files (gjp/output_files.h) and the registry of their temporary
// files: a fixed table of paths, since a signal handler may neither allocate
// nor take locks.
#include "gjp/output_files.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>

#include "file_commit.h"

namespace gjp {
namespace {

enum SlotState : int { free_slot = 0, writing = 1, registered = 2 };

struct Slot {
    std::atomic<int> state{free_slot};
    char path[4096];
};

// Writes in progress at once: one per output of a run (a few) and one per
// thread of a program that writes from several.
constexpr int slot_count = 64;
Slot slots[slot_count];

void on_ending_signal(int signal) {
    remove_unfinished_files();
    std::signal(signal, SIG_DFL);
    std::raise(signal);
}

}  // namespace

void write_text_file(const std::string &path, const std::string &text) {
    detail::UnfinishedFile tmp(path, detail::extension_of(path));
    std::FILE *f = std::fopen(tmp.path().c_str(), "w");
    if (!f) throw Error("cannot write " + path + ": " + detail::os_error(errno));
    bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    int err = ok ? 0 : errno;
    if (std::fclose(f) != 0 && ok) ok = false, err = errno;
    if (!ok) throw Error("cannot write " + path + ": " + detail::os_error(err));
    tmp.commit();
}

void remove_unfinished_files() noexcept {
    for (Slot &s : slots)
        if (s.state.load(std::memory_order_acquire) == registered) ::unlink(s.path);
}

void remove_unfinished_files_on_signals() {
    std::signal(SIGXFSZ, SIG_IGN);
    for (int signal : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) {
        struct sigaction action {};
        action.sa_handler = on_ending_signal;
        sigemptyset(&action.sa_mask);
        sigaction(signal, &action, nullptr);
    }
}

namespace detail {

namespace {

// The slot now holding `path`, or -1 when all are taken (the file is then
// still removed on errors, only not on signals).
int register_file(const std::string &path) {
    if (path.size() >= sizeof(Slot::path)) return -1;
    for (int i = 0; i < slot_count; i++) {
        int expected = free_slot;
        if (slots[i].state.compare_exchange_strong(expected, writing, std::memory_order_acq_rel)) {
            std::memcpy(slots[i].path, path.c_str(), path.size() + 1);
            slots[i].state.store(registered, std::memory_order_release);
            return i;
        }
    }
    return -1;
}

void unregister_file(int slot) {
    if (slot >= 0) slots[slot].state.store(free_slot, std::memory_order_release);
}

}  // namespace

UnfinishedFile::UnfinishedFile(const std::string &target, const std::string &extension)
    : target_(target), tmp_(temp_name(target, extension)) {
    check_writable_dir(target);
    slot_ = register_file(tmp_);
}

UnfinishedFile::~UnfinishedFile() {
    if (!done_) remove_quietly(tmp_);
    unregister_file(slot_);
}

void UnfinishedFile::commit() {
    done_ = true;
    detail::commit(tmp_, target_);
}

}  // namespace detail
}  // namespace gjp
