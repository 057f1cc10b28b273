/* The smallest C program against libfhgpc: checks that the library linked is
 * the one the header describes. Build:
 *   cc minimal.c $(pkg-config --cflags --libs fhgpc)
 */
#include <stdio.h>

#include "fhgpc.h"

int main(void) {
    if (fhgpc_abi_version() != FHGPC_ABI_VERSION) {
        fprintf(stderr, "ABI mismatch: header %u, library %u\n",
                (unsigned)FHGPC_ABI_VERSION, (unsigned)fhgpc_abi_version());
        return 1;
    }
    printf("libfhgpc %s, ABI %u\n", fhgpc_version(), (unsigned)fhgpc_abi_version());
    return 0;
}
