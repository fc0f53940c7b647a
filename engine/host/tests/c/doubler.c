/* A primitive written in C against include/bt_plugin.h, for tests/c_plugin.rs.
 *
 * `CDouble` reads the float port `x` (default 1.5, constrained to [0, 100)), returns RUNNING once,
 * then writes `y = 2x`, logs "c plugin: y = <y>" and succeeds. Variants, by -D flag:
 *   ZERO_LEAF  the primitive's LeafVTable is left zero-filled;
 *   NULL_TICK  only its `tick` entry is null;
 *   NO_ENTRY   the entry symbol has another name;
 *   ABI_V1     an ABI v1 plugin: `bt_plugin_entry_v1`, `BtPortDeclV1` ports, no constraints;
 *   ARM_PORT   a third port, the string `side`, flagged NAMES_ARM and with a metadata bit no host
 *              knows yet (bit 20), which the host ignores;
 *   UNKNOWN_CHECK  `x` has a check bit no host knows (bit 10), which the host refuses. */
#include "bt_plugin.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The generated header's layout, checked against the Rust side's (the test writes the numbers). */
#include "layout_asserts.h"

static int entry_calls = 0;

/* How many times the host called the entry point (the loader caches tables per process). */
int bt_test_entry_calls(void) { return entry_calls; }

static BtStr str(const char *s) {
    BtStr r;
    r.ptr = (const uint8_t *)s;
    r.len = strlen(s);
    return r;
}

typedef struct {
    int ticks;
} Doubler;

static BtCode create(BtStr config, void **out, BtStrBuf *err) {
    (void)config;
    if (out == NULL) return BT_CODE_BAD_ARGUMENT;
    Doubler *d = calloc(1, sizeof *d);
    if (d == NULL) {
        const char *m = "out of memory";
        size_t n = strlen(m) < err->cap ? strlen(m) : err->cap;
        memcpy(err->ptr, m, n);
        err->len = n;
        return BT_CODE_OTHER;
    }
    *out = d;
    return BT_CODE_OK;
}

static BtStatus fail(const HostVTable *host, BtHostCtx *ctx) {
    host->log(ctx, BT_LEVEL_ERROR, host->last_error(ctx));
    return BT_STATUS_FAILURE;
}

static BtStatus tick(void *leaf, const HostVTable *host, BtHostCtx *ctx) {
    /* A C plugin checks the host table as the Rust SDK does, before reading past its header. */
#ifdef ABI_V1
    const uint32_t abi = BT_ABI_VERSION_V1;
#else
    const uint32_t abi = BT_ABI_VERSION;
#endif
    if (leaf == NULL || host == NULL || host->abi_version != abi ||
        host->size < sizeof(HostVTable))
        return BT_STATUS_FAILURE;
    Doubler *d = leaf;
    BtValue x;
    memset(&x, 0, sizeof x);
    if (host->get_input(ctx, str("x"), &x) != BT_CODE_OK) return fail(host, ctx);
    if (x.tag != BT_VALUE_TAG_FLOAT) {
        host->log(ctx, BT_LEVEL_ERROR, str("x is not a float"));
        return BT_STATUS_FAILURE;
    }
    if (++d->ticks < 2) return BT_STATUS_RUNNING;
    d->ticks = 0;
    BtValue y;
    memset(&y, 0, sizeof y);
    y.tag = BT_VALUE_TAG_FLOAT;
    y.f = 2.0 * x.f;
    if (host->set_output(ctx, str("y"), &y) != BT_CODE_OK) return fail(host, ctx);
    char msg[64];
    snprintf(msg, sizeof msg, "c plugin: y = %g", y.f);
    host->log(ctx, BT_LEVEL_INFO, str(msg));
    return BT_STATUS_SUCCESS;
}

static void halt(void *leaf, const HostVTable *host, BtHostCtx *ctx) {
    (void)host;
    (void)ctx;
    if (leaf != NULL) ((Doubler *)leaf)->ticks = 0;
}

static void drop_leaf(void *leaf) { free(leaf); }

static uint32_t taxonomy[1] = {99};
#ifdef ARM_PORT
#define N_PORTS 3
#else
#define N_PORTS 2
#endif
#ifdef ABI_V1
static BtPortDeclV1 ports[N_PORTS];
#else
static BtPortDecl ports[N_PORTS];
#endif
static LeafVTable leaves[1];
static BtPluginTable table;

#if defined(NO_ENTRY)
const BtPluginTable *not_the_entry(void)
#elif defined(ABI_V1)
const BtPluginTable *bt_plugin_entry_v1(void)
#else
const BtPluginTable *bt_plugin_entry_v2(void)
#endif
{
    entry_calls++;
    memset(ports, 0, sizeof ports);
    ports[0].name = str("x");
    ports[0].ty = BT_PORT_TYPE_FLOAT;
    ports[0].direction = BT_DIRECTION_INPUT;
    ports[0].default_kind = BT_DEFAULT_KIND_VALUE;
    ports[0].default_value.tag = BT_VALUE_TAG_FLOAT;
    ports[0].default_value.f = 1.5;
    ports[0].doc = str("the input");
#ifndef ABI_V1
    ports[0].constraints.flags = BT_CONSTRAINT_FLAGS_MIN | BT_CONSTRAINT_FLAGS_MAX |
                                 BT_CONSTRAINT_FLAGS_MAX_EXCLUSIVE;
    ports[0].constraints.min = 0.0;
    ports[0].constraints.max = 100.0;
#ifdef UNKNOWN_CHECK
    ports[0].constraints.flags |= 1u << 10;
#endif
#endif
    ports[1].name = str("y");
    ports[1].ty = BT_PORT_TYPE_FLOAT;
    ports[1].direction = BT_DIRECTION_OUTPUT;
    ports[1].default_kind = BT_DEFAULT_KIND_OPTIONAL;
    ports[1].doc = str("2 x");
#ifdef ARM_PORT
    ports[2].name = str("side");
    ports[2].ty = BT_PORT_TYPE_STRING;
    ports[2].direction = BT_DIRECTION_INPUT;
    ports[2].default_kind = BT_DEFAULT_KIND_VALUE;
    ports[2].default_value.tag = BT_VALUE_TAG_STRING;
    ports[2].default_value.s = str("left");
    ports[2].doc = str("the arm");
    ports[2].constraints.flags = BT_CONSTRAINT_FLAGS_NAMES_ARM | (1u << 20);
#endif

    memset(leaves, 0, sizeof leaves);
#ifdef ZERO_LEAF
    (void)create;
    (void)tick;
    (void)halt;
    (void)drop_leaf;
    (void)taxonomy;
#else
    leaves[0].manifest.name = str("CDouble");
    leaves[0].manifest.doc = str("Doubles x into y, in C.");
    leaves[0].manifest.taxonomy = taxonomy;
    leaves[0].manifest.taxonomy_len = 1;
    leaves[0].manifest.control_mode = BT_CONTROL_MODE_NONE;
    leaves[0].manifest.category = BT_CATEGORY_ACTION;
    leaves[0].manifest.ports = (const BtPortDecl *)ports;
    leaves[0].manifest.ports_len = N_PORTS;
    leaves[0].create = create;
#ifdef NULL_TICK
    (void)tick;
#else
    leaves[0].tick = tick;
#endif
    leaves[0].halt = halt;
    leaves[0].drop = drop_leaf;
#endif

#ifdef ABI_V1
    table.abi_version = BT_ABI_VERSION_V1;
#else
    table.abi_version = BT_ABI_VERSION;
#endif
    table.size = sizeof table;
    table.api_crate_version = str("c test plugin");
    table.primitives = leaves;
    table.primitives_len = 1;
    return &table;
}
