#pragma once
// Shared by the cli tests: a fresh folder per test and the `surge` executable run as a user
// would run it (exit code and everything it printed).
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

// "The output says X": EXPECT_THAT(r.output, HasSubstr("X")), or Not(HasSubstr("X")).
using ::testing::HasSubstr;
using ::testing::Not;

namespace surge::cli::test {

namespace fs = std::filesystem;

// SURGE_TEST_OUTPUT_DIR/<suite>.<test>, emptied; one per test, so `ctest -j` is safe.
inline fs::path fresh_dir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const fs::path dir = fs::path(SURGE_TEST_OUTPUT_DIR) /
                         (std::string(info->test_suite_name()) + "." + info->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

inline std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline void write_text(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
}

// The dam-break case folder, quoted for the shell: the short run the command-line tests use.
inline const std::string kDamBreak = std::string("'") + SURGE_SOURCE_DIR + "/cases/dam_break'";

struct Ran {
    int code = -1;       // the exit code
    std::string output;  // stdout and stderr
};

// Runs `surge ARGS` in `cwd`; ARGS is passed to the shell as written.
inline Ran run_surge(const std::string& args, const fs::path& cwd) {
    const fs::path log = cwd / "surge-output.log";
    const std::string cmd = "cd '" + cwd.string() + "' && '" + SURGE_EXE + "' " + args + " > '" +
                            log.string() + "' 2>&1";
    const int status = std::system(cmd.c_str());
    Ran r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.output = slurp(log);
    return r;
}

// Starts `surge ARGS...` in `cwd` without waiting, stdout and stderr into `log`; the child keeps
// the default action for every signal (a shell's background job would ignore SIGINT).
inline pid_t spawn_surge(const std::vector<std::string>& args, const fs::path& cwd,
                         const fs::path& log) {
    const pid_t pid = fork();
    if (pid != 0) return pid;
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || chdir(cwd.c_str()) != 0) _exit(127);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv{const_cast<char*>(SURGE_EXE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(SURGE_EXE, argv.data());
    _exit(127);
}

// Polls `ready` every 20 ms until it holds or `timeout_s` has passed; returns whether it held.
inline bool wait_until(const std::function<bool()>& ready, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!ready()) {
        if (std::chrono::steady_clock::now() > end) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
}

// Waits until `ready` holds (at most timeout_s), then sends `sig` to the child `pid` and reaps
// it, its wait status in `status`; returns whether `ready` held before the signal.
inline bool signal_when(pid_t pid, const std::function<bool()>& ready, int sig, int& status,
                        double timeout_s = 60.0) {
    const bool held = wait_until(ready, timeout_s);
    kill(pid, sig);
    status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    return held;
}

}  // namespace surge::cli::test
