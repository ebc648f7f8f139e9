// A helper of archive_kill_resume.cmake: runs a command and SIGKILLs it as soon as the
// archive it writes holds at least K records, so that the kill falls mid-run at a point
// the test can read back (how many runs were archived) instead of at a time it guesses.
//   kill_when_archived ARCHIVE K command args...
// Exit 0 when the command was killed; 1 when it ended on its own first (the run is too
// short for the test: make it longer).
#include <flextune/archive/archive.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: kill_when_archived ARCHIVE K command args...\n");
    return 2;
  }
  const std::filesystem::path path = argv[1];
  const long k = std::atol(argv[2]);
  const pid_t child = ::fork();
  if (child == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::execvp(argv[3], argv + 3);
    std::perror("exec");
    ::_exit(127);
  }
  while (true) {
    int status = 0;
    if (::waitpid(child, &status, WNOHANG) == child) {
      std::fprintf(stderr, "the command ended before %ld records were archived\n", k);
      return 1;
    }
    long held = 0;
    try {
      std::error_code ec;
      if (std::filesystem::exists(path, ec)) {
        flextune::archive::ArchiveOptions o;
        o.path = path;
        o.read_only = true;
        held = flextune::archive::Archive(o).size();
      }
    } catch (const std::exception&) {
      held = 0;  // the header not yet there: look again
    }
    if (held >= k) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      std::printf("killed the command (SIGKILL) with %ld records archived\n", held);
      return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL ? 0 : 1;
    }
    ::usleep(500);
  }
}
