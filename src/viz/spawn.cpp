// Helper programs without a shell (see include/juggler/viz/spawn.h).
#include "juggler/viz/spawn.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>

extern char** environ;

namespace juggler::viz {

RunResult run_program(const std::vector<std::string>& argv, const RunOptions& o) {
  RunResult r;
  if (argv.empty() || argv[0].empty()) {
    r.error = "run_program: no program named";
    return r;
  }
  int pipe_fd[2] = {-1, -1};
  if (o.capture_output && ::pipe2(pipe_fd, O_CLOEXEC) != 0) {
    r.error = argv[0] + ": cannot create a pipe: " + std::strerror(errno);
    return r;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  int rc = 0;
  if (!o.cwd.empty()) rc = rc ? rc : posix_spawn_file_actions_addchdir_np(&fa, o.cwd.c_str());
  rc = rc ? rc : posix_spawn_file_actions_addopen(&fa, 0, o.stdin_path.empty() ? "/dev/null" : o.stdin_path.c_str(), O_RDONLY, 0);
  if (o.capture_output) {
    rc = rc ? rc : posix_spawn_file_actions_adddup2(&fa, pipe_fd[1], 1);
    rc = rc ? rc : posix_spawn_file_actions_adddup2(&fa, pipe_fd[1], 2);
  } else {
    rc = rc ? rc : posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    rc = rc ? rc : posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  if (rc == 0) rc = posix_spawnp(&pid, argv[0].c_str(), &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (pipe_fd[1] >= 0) ::close(pipe_fd[1]);
  if (rc != 0) {
    if (pipe_fd[0] >= 0) ::close(pipe_fd[0]);
    r.error = argv[0] + (rc == ENOENT ? std::string(": not found on PATH (or its folder or stdin file is missing)")
                                      : ": cannot start: " + std::string(std::strerror(rc)));
    return r;
  }
  if (pipe_fd[0] >= 0) {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(pipe_fd[0], buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      const std::size_t room = o.max_output > r.output.size() ? o.max_output - r.output.size() : 0;
      r.output.append(buf, std::min(room, static_cast<std::size_t>(n)));
    }
    ::close(pipe_fd[0]);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      r.error = argv[0] + ": waitpid: " + std::strerror(errno);
      return r;
    }
  }
  if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
    if (r.exit_code != 0) r.error = argv[0] + " failed (exit " + std::to_string(r.exit_code) + ")";
  } else if (WIFSIGNALED(status)) {
    r.error = argv[0] + " was killed by signal " + std::to_string(WTERMSIG(status));
  }
  return r;
}

bool gnuplot_available() { return run_program({"gnuplot", "--version"}).ok(); }

std::string run_gnuplot(const std::string& dir, const std::string& script_name) {
  RunOptions o;
  o.cwd = dir;
  o.stdin_path = script_name;  // opened after the chdir: relative to dir
  o.capture_output = true;
  o.max_output = 2000;
  const RunResult r = run_program({"gnuplot"}, o);
  if (r.ok()) return "";
  std::string why = r.error;
  if (r.exit_code < 0 && r.error.find("not found") != std::string::npos) why += "; install Debian gnuplot-nox";
  if (!r.output.empty()) why += ": " + r.output.substr(0, r.output.find('\n', 200));
  return why;
}

}  // namespace juggler::viz
