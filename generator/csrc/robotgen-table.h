/* robotgen-table.h: what a robot's CPython extension table declares (plain C: no Python or
 * NumPy header, so that the robot's own part of the extension compiles in a few milliseconds).
 *
 * The extension has two translation units:
 *   robotgen-pyext.c      the machinery, the same for every robot (shipped with the generator;
 *                         a build compiles it first, while the robot is still being derived)
 *   <robot>_pyext.c       the robot's table (templates/pyext.c.j2): one robotgen_function per
 *                         generated function, one robotgen_module, and PyInit_<module>, which
 *                         returns robotgen_module_init(&module).
 */
#ifndef ROBOTGEN_TABLE_H
#define ROBOTGEN_TABLE_H

/* Capacities of a function's signature and of CasADi's argument and result pointers
 * (sz_arg, sz_res; render.py refuses a build beyond them). */
#define ROBOTGEN_MAX_IN 8
#define ROBOTGEN_MAX_OUT 16
#define ROBOTGEN_MAX_ARG 16
#define ROBOTGEN_MAX_RES 16
/* doubles of a call's work and scratch together, which live on the stack (1 MiB) */
#define ROBOTGEN_MAX_WORK 131072

/* A CasADi-generated function (casadi_real double, casadi_int long long int: CasADi's own
 * defaults, which the build never overrides; the table's initialisers check the types). */
typedef int (*robotgen_fn)(const double** arg, double** res, long long int* iw, double* w,
                           int mem);

typedef struct {
    const char* robot;
    const char* name;
    const char* doc;
    robotgen_fn fn;
    int n_in;
    const char* in_names[ROBOTGEN_MAX_IN];
    long in_size[ROBOTGEN_MAX_IN];
    int n_out;
    const char* out_names[ROBOTGEN_MAX_OUT];
    long out_rows[ROBOTGEN_MAX_OUT];
    long out_cols[ROBOTGEN_MAX_OUT];
    int out_vec[ROBOTGEN_MAX_OUT];   /* 1: a vector, returned with shape (rows,) */
    const char* text_signature;      /* e.g. "(q, qd)" */
} robotgen_function;

typedef struct {
    const char* module;              /* the extension's module name, e.g. "_sawyer_<tag>" */
    const char* doc;
    const char* robot;
    int n_joints;
    const char* tag;
    const robotgen_function* functions;
    int count;
    /* work sizes, the largest over the functions (CasADi's sz_arg, sz_res, sz_iw, sz_w), and
     * the doubles of a call's column-major matrix outputs (transposed into C order) */
    long sz_arg, sz_res, sz_iw, sz_w, sz_scratch;
} robotgen_module;

/* PyObject is CPython's `struct _object`: the declaration needs no Python header. */
struct _object;
struct _object* robotgen_module_init(const robotgen_module* module);

#if defined(__GNUC__) || defined(__clang__)
#define ROBOTGEN_EXPORT __attribute__((visibility("default")))
#else
#define ROBOTGEN_EXPORT
#endif

#endif /* ROBOTGEN_TABLE_H */
