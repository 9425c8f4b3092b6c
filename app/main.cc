// wcs: the command-line program (wcs::app::Main).

#include "wcs/app/cli.h"
#include "wcs/common/allocator.h"

int main(int argc, char** argv) {
  wcs::KeepFreedMemory();
  return wcs::app::Main(argc, argv);
}
