// The rover's uplink path: bytes as a SignedPlan, verified under a key (a forged plan must be
// refused, never crash); and, first byte odd, the rest as a PlanBody signed with that key, so
// that the body's parse behind a good signature is fuzzed too.
#include "fuzz_input.h"
#include "vgm/plan/plan_signing.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const vgm::KeyPair keys = vgm::GenerateKeyPair();
  if (size == 0) return 0;
  const std::string rest = vgm::fuzz::Text(data + 1, size - 1);
  vgm::v1::SignedPlan plan;
  if (data[0] & 1) {
    vgm::v1::PlanBody body;
    if (!body.ParseFromString(rest)) return 0;
    plan = vgm::SignPlan(body, keys.secret_key);
  } else if (!plan.ParseFromString(rest)) {
    return 0;
  }
  (void)vgm::VerifyPlan(plan, keys.public_key);
  return 0;
}
