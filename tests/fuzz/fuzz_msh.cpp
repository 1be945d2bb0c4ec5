// libFuzzer target: the .msh reader (4.1 and 2.2: it dispatches on $MeshFormat) (see fuzz_reader.h).
#include "fuzz_reader.h"

HC_FUZZ_VOLUME_READER(Msh41)
