// What the library writes on std::cerr (warnings), held line by line until the caller knows the
// outcome: the CLI prints them only after success (an error must be the only line), the Python
// module turns them into warnings. Progress does not pass through here (util/progress.hpp).
#pragma once
#include <mutex>
#include <streambuf>
#include <string>
#include <vector>

namespace microtiles {

class HeldLines : public std::streambuf {
 public:
  // The complete lines so far and an unfinished last one, and forgets them.
  std::vector<std::string> take() {
    std::lock_guard<std::mutex> lock(m_);
    if (!line_.empty()) held_.push_back(std::move(line_));
    line_.clear();
    std::vector<std::string> out;
    out.swap(held_);
    return out;
  }
  // The same without forgetting them.
  std::vector<std::string> peek() {
    std::lock_guard<std::mutex> lock(m_);
    std::vector<std::string> out = held_;
    if (!line_.empty()) out.push_back(line_);
    return out;
  }

 protected:
  int overflow(int c) override {
    if (c != traits_type::eof()) {
      std::lock_guard<std::mutex> lock(m_);
      put(char(c));
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    std::lock_guard<std::mutex> lock(m_);
    for (std::streamsize i = 0; i < n; ++i) put(s[i]);
    return n;
  }

 private:
  void put(char c) {
    if (c != '\n') {
      line_ += c;
      return;
    }
    held_.push_back(std::move(line_));
    line_.clear();
  }
  std::mutex m_;
  std::string line_;
  std::vector<std::string> held_;
};

}  // namespace microtiles
