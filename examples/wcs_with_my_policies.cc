// wcs-with-my-policies: the whole wcs command line (wcs::app::Main) with two more allocation
// policies, one-at-a-time and all-to-best (my_policies.h), registered before it starts. Every
// command that takes policies by name offers them:
//
//   wcs-with-my-policies simulate SCENARIO --policy one-at-a-time,all-to-best,control-aware
//   wcs-with-my-policies evaluate SCENARIO --policy all-to-best,one-at-a-time,myopic-optimal
//   wcs-with-my-policies sweep SWEEP.yaml      (with policies: [all-to-best, control-aware])
//   wcs-with-my-policies linearisation-study ... --policy all-to-best

#include "my_policies.h"
#include "wcs/app/cli.h"
#include "wcs/common/allocator.h"

int main(int argc, char** argv) {
  wcs::KeepFreedMemory();  // as the wcs program does (wcs/common/allocator.h)
  my_policies::RegisterMyPolicies();
  return wcs::app::Main(argc, argv);
}
