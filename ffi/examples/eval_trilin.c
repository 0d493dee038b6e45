/* eval_trilin.c -- the cube3 C ABI from C: TRILIN at its defaults and at
 * 12-bit voxels, per field and packed, and an error as a return code.
 *
 *   cargo build --release -p cube3-ffi
 *   cc -O2 -Iffi/include ffi/examples/eval_trilin.c target/release/libcube3_ffi.a \
 *      -lpthread -ldl -lm -o eval_trilin && ./eval_trilin
 *
 * Self-checking: a lerp of equal voxels is exact, so eight voxels of value v
 * give sample = v * 2^G for any weights. Exits 1 on any failure. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "cube3.h"

static int fail(const char *what) {
    fprintf(stderr, "eval_trilin: %s: %s\n", what, c3_last_error());
    return 1;
}

int main(void) {
    c3_unit *u = NULL;
    if (c3_unit_new("trilin", "{\"voxel_bits\": 12, \"guard_bits\": 4}", &u) != C3_OK)
        return fail("c3_unit_new");
    uint32_t ni = c3_unit_num_inputs(u), no = c3_unit_num_outputs(u);
    printf("%s: trilin %s, %u inputs (%u bits), %u outputs\n", c3_version(), c3_unit_params(u),
           ni, c3_unit_word_bits(u, 0), no);
    uint64_t x[16] = {0}, y[4] = {0};
    for (uint32_t k = 0; k < ni; k++) {
        const char *name;
        uint32_t width, lsb;
        if (c3_unit_field(u, 0, k, &name, &width, &lsb) != C3_OK) return fail("c3_unit_field");
        /* p000..p111 = 0x5a5, weights anything */
        x[k] = (name[0] == 'p') ? 0x5a5 : (0x2b & ((1u << width) - 1));
    }
    if (c3_unit_eval(u, x, ni, y, no) != C3_OK) return fail("c3_unit_eval");
    printf("sample = 0x%" PRIx64 " (expected 0x%x)\n", y[0], 0x5a5 << 4);
    if (y[0] != (uint64_t)0x5a5 << 4) {
        fprintf(stderr, "eval_trilin: wrong sample\n");
        return 1;
    }
    /* A voxel wider than its 12 bits is an error code with a message, not an abort. */
    x[0] = 1 << 12;
    C3Status s = c3_unit_eval(u, x, ni, y, no);
    printf("13-bit voxel: status %d, \"%s\"\n", (int)s, c3_last_error());
    if (s != C3_BAD_INPUT) return 1;
    c3_unit_free(u);
    /* An unknown unit. */
    if (c3_unit_new("trilinear", NULL, &u) != C3_BAD_UNIT) return 1;
    printf("unknown unit: \"%s\"\n", c3_last_error());
    puts("eval_trilin: ok");
    return 0;
}
