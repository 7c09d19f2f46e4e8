// In the ordinary build each fuzz target is this program: it runs the target on every file of
// the folders (or files) it is given, the corpus in the repo, so that ctest replays every input
// the fuzzer ever kept (and every crash it found, as a regression test). With -DVGM_FUZZ=ON and
// clang, libFuzzer's main replaces it (deploy/fuzz.sh).
//
// With VGM_FUZZ_MUTATE_S=N it then mutates the corpus for N seconds: random bit flips, byte
// changes, insertions, erasures and splices of the inputs, seeded by VGM_FUZZ_SEED (default 1).
// No coverage feedback, so it is a weaker fuzzer than libFuzzer, but it needs no clang and runs
// under the ordinary sanitizer build: this is how CI fuzzes every target for a bounded time.
// Each input is written to VGM_FUZZ_LAST (if set) before it runs, so a crash can be replayed.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

void Run(const std::string& bytes, const char* last_path) {
  if (last_path != nullptr) {
    std::ofstream(last_path, std::ios::binary | std::ios::trunc)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

std::string Mutate(std::string input, const std::vector<std::string>& corpus,
                   std::mt19937_64& rng) {
  static const uint8_t kInteresting[] = {0, 1, 0x7f, 0x80, 0xff, 0xfe, 0x10, 0x40};
  const int edits = 1 + static_cast<int>(rng() % 8);
  for (int e = 0; e < edits; ++e) {
    const size_t at = input.empty() ? 0 : rng() % input.size();
    switch (rng() % 6) {
      case 0:
        if (!input.empty()) input[at] = static_cast<char>(input[at] ^ (1u << (rng() % 8)));
        break;
      case 1:
        if (!input.empty()) input[at] = static_cast<char>(kInteresting[rng() % 8]);
        break;
      case 2:
        input.insert(at, 1 + rng() % 4, static_cast<char>(rng()));
        break;
      case 3:
        if (!input.empty()) input.erase(at, 1 + rng() % std::min<size_t>(8, input.size() - at));
        break;
      case 4:
        if (!input.empty()) input.insert(at, input.substr(rng() % input.size(), 1 + rng() % 16));
        break;
      default: {  // splice: the head of this input, the tail of another
        const std::string& other = corpus[rng() % corpus.size()];
        if (!other.empty()) input = input.substr(0, at) + other.substr(rng() % other.size());
        break;
      }
    }
  }
  if (input.size() > 65536) input.resize(65536);
  return input;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path arg(argv[i]);
    if (std::filesystem::is_directory(arg)) {
      for (const auto& entry : std::filesystem::directory_iterator(arg)) {
        if (entry.is_regular_file()) inputs.push_back(entry.path());
      }
    } else {
      inputs.push_back(arg);
    }
  }
  std::sort(inputs.begin(), inputs.end());
  if (inputs.empty()) {
    std::cerr << "replay: no inputs (an empty corpus tests nothing)" << std::endl;
    return 1;
  }
  const char* last_path = std::getenv("VGM_FUZZ_LAST");
  std::vector<std::string> corpus;
  for (const auto& path : inputs) {
    std::ifstream in(path, std::ios::binary);
    corpus.emplace_back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Run(corpus.back(), last_path);
  }
  std::cout << "replay: " << inputs.size() << " inputs, none crashed" << std::endl;

  const char* mutate_s = std::getenv("VGM_FUZZ_MUTATE_S");
  if (mutate_s == nullptr) return 0;
  const char* seed = std::getenv("VGM_FUZZ_SEED");
  std::mt19937_64 rng(seed != nullptr ? std::strtoull(seed, nullptr, 10) : 1);
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(static_cast<int64_t>(1000 * std::atof(mutate_s)));
  int64_t runs = 0;
  while (std::chrono::steady_clock::now() < end) {
    Run(Mutate(corpus[rng() % corpus.size()], corpus, rng), last_path);
    ++runs;
  }
  std::cout << "mutate: " << runs << " mutated inputs in " << mutate_s << " s, none crashed"
            << std::endl;
  return 0;
}
