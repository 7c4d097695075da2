/* robotgen-pyext.c: the machinery of every robot's CPython extension (static code, shipped
 * with the generator; a build compiles it into each extension, first of all its files, while
 * the robot is still being derived; the tests also compile it on its own, warning-checked).
 *
 * The robot's own translation unit (templates/pyext.c.j2, plain C: robotgen-table.h) holds the
 * table of its functions and sizes, and PyInit_<module>, which calls robotgen_module_init().
 * Nothing here depends on the robot: every size is read from the table at run time.
 *
 * Each emitted function is a callable object (vectorcall, no Python frame in between):
 *
 *   f(inputs...)          one state: vectors of shape (size,) in; (rows,) or (rows, cols) out
 *   f.batch(inputs...)    N states: arrays (N, size) in; (N, rows) or (N, rows, cols) out
 *
 * A float64 C-contiguous ndarray of the right shape is read in place (fast path); anything else
 * is converted like np.asarray(x, dtype=float) first, except what that would silently corrupt
 * (complex numbers, masked arrays, non-numeric objects), which raises TypeError. Every call
 * returns new C-order arrays (never views of internal buffers). Work arrays live on the stack
 * (sized from the table): calls are thread-safe, and batch releases the GIL while it computes,
 * on one thread unless $ROBOTGEN_BATCH_THREADS (read at import: a number, or "auto" for one
 * per CPU) allows more.
 */
#define PY_SSIZE_T_CLEAN /* Python.h comes first; its pyconfig.h defines _GNU_SOURCE */
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include "robotgen-table.h"

#include <pthread.h>
#include <sched.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef double casadi_real;
typedef long long int casadi_int;
typedef robotgen_function FunctionInfo;

/* The module's table (robotgen_module_init): each extension links its own copy of this file. */
static const robotgen_module* table = NULL;


typedef struct {
    PyObject_HEAD
    vectorcallfunc vectorcall;
    const FunctionInfo* info;
    PyTypeObject* result_type;   /* a named tuple type (struct sequence) for several outputs */
} FunctionObject;

/* ------------------------------------------------------------------------------------------ */
/* Arguments: positional or by input name, exactly once each.                                 */

static int collect_args(const FunctionInfo* f, const char* what, PyObject* const* args,
                        Py_ssize_t nargs, PyObject* kwnames, PyObject** given, PyObject** out) {
    Py_ssize_t nkw = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
    Py_ssize_t i, j;
    if (out != NULL) *out = NULL;
    if (nargs > f->n_in) goto count_error;
    for (i = 0; i < f->n_in; ++i) given[i] = i < nargs ? args[i] : NULL;
    for (j = 0; j < nkw; ++j) {
        PyObject* key = PyTuple_GET_ITEM(kwnames, j);
        if (out != NULL && PyUnicode_CompareWithASCIIString(key, "out") == 0) {
            *out = args[nargs + j];     /* batch(..., out=...): preallocated outputs */
            continue;
        }
        for (i = 0; i < f->n_in; ++i)
            if (PyUnicode_CompareWithASCIIString(key, f->in_names[i]) == 0) break;
        if (i == f->n_in) {
            PyErr_Format(PyExc_TypeError, "%s%s() got an unexpected keyword argument %R",
                         f->name, what, key);
            return -1;
        }
        if (given[i] != NULL) {
            PyErr_Format(PyExc_TypeError, "%s%s() got multiple values for argument '%s'",
                         f->name, what, f->in_names[i]);
            return -1;
        }
        given[i] = args[nargs + j];
    }
    for (i = 0; i < f->n_in; ++i)
        if (given[i] == NULL) goto count_error;
    return 0;
count_error:
    {
        char names[256] = "";
        for (i = 0; i < f->n_in; ++i) {
            if (i) strncat(names, ", ", sizeof(names) - strlen(names) - 1);
            strncat(names, f->in_names[i], sizeof(names) - strlen(names) - 1);
        }
        PyErr_Format(PyExc_TypeError, "%s%s() takes %d argument%s (%s), got %zd", f->name, what,
                     f->n_in, f->n_in == 1 ? "" : "s", names,
                     nargs + nkw - (out != NULL && *out != NULL ? 1 : 0));
    }
    return -1;
}

/* ------------------------------------------------------------------------------------------ */
/* Inputs. The fast path reads a float64 C-contiguous ndarray of the expected shape in place;  */
/* anything else goes through numpy's conversion (like np.asarray(x, dtype=float)).            */

static int shape_error(PyArrayObject* a, const char* fname, const char* what, const char* arg,
                       const char* expected) {
    PyObject* shape = PyObject_GetAttrString((PyObject*)a, "shape");
    if (shape == NULL) return -1;
    PyErr_Format(PyExc_ValueError, "%s%s: %s must have shape %s, got %R", fname, what, arg,
                 expected, shape);
    Py_DECREF(shape);
    return -1;
}

/* Refuses what a float conversion would silently corrupt: complex numbers (the imaginary part
 * would be dropped), masked arrays (the mask would be lost), and anything that is not numeric
 * (strings, None, objects). Called on the slow path only. */
static int refuse_input(PyObject* obj, PyArrayObject* natural, const char* fname, const char* what) {
    if (PyArray_Check(obj) && !PyArray_CheckExact(obj) && PyObject_HasAttrString(obj, "_mask")) {
        PyErr_Format(PyExc_TypeError, "%s%s: masked arrays are not accepted (the mask would be "
                     "ignored); pass np.ma.filled(x) or the data you mean", fname, what);
        return -1;
    }
    if (PyArray_ISCOMPLEX(natural)) {
        PyErr_Format(PyExc_TypeError, "%s%s: complex input is not accepted (the imaginary part "
                     "would be dropped); pass real numbers", fname, what);
        return -1;
    }
    if (PyArray_ISSTRING(natural)) {     /* as float("a"): ValueError */
        PyErr_Format(PyExc_ValueError, "%s%s: expected real numbers, got text", fname, what);
        return -1;
    }
    if (!(PyArray_ISBOOL(natural) || PyArray_ISINTEGER(natural) || PyArray_ISFLOAT(natural))) {
        PyObject* type = PyObject_Type(obj);
        PyErr_Format(PyExc_TypeError, "%s%s: expected real numbers (an array or sequence of "
                     "floats), got %R", fname, what, type);
        Py_XDECREF(type);
        return -1;
    }
    return 0;
}

/* Returns a float64 C-contiguous array viewing or holding obj (new reference). */
static PyArrayObject* as_float_array(PyObject* obj, const char* fname, const char* what) {
    PyArrayObject* natural;
    PyArrayObject* a;
    if (PyArray_CheckExact(obj)) {
        a = (PyArrayObject*)obj;
        if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_ISCARRAY_RO(a)) {
            Py_INCREF(obj);
            return a;
        }
    }
    natural = (PyArrayObject*)PyArray_FROMANY(obj, NPY_NOTYPE, 0, 0, 0);
    if (natural == NULL) return NULL;
    if (refuse_input(obj, natural, fname, what) < 0) {
        Py_DECREF(natural);
        return NULL;
    }
    a = (PyArrayObject*)PyArray_FROMANY((PyObject*)natural, NPY_DOUBLE, 0, 0,
                                        NPY_ARRAY_CARRAY_RO | NPY_ARRAY_FORCECAST);
    Py_DECREF(natural);
    return a;
}

/* One state: the input must have shape (size,). */
static const double* vector_input(const FunctionInfo* f, int i, PyObject* obj,
                                  PyArrayObject** owned) {
    PyArrayObject* a;
    if (PyArray_CheckExact(obj)) {
        a = (PyArrayObject*)obj;
        if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_ISCARRAY_RO(a) && PyArray_NDIM(a) == 1
            && PyArray_DIM(a, 0) == f->in_size[i])
            return (const double*)PyArray_DATA(a);
    }
    a = as_float_array(obj, f->name, "");
    if (a == NULL) return NULL;
    *owned = a;
    if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != f->in_size[i]) {
        char expected[64];
        PyOS_snprintf(expected, sizeof(expected), "(%ld,)", (long)f->in_size[i]);
        shape_error(a, f->name, "", f->in_names[i], expected);
        return NULL;
    }
    return (const double*)PyArray_DATA(a);
}

/* ------------------------------------------------------------------------------------------ */
/* Outputs: new arrays; CasADi writes matrices column-major into scratch, copied out in C order. */

static PyObject* new_output(const FunctionInfo* f, int k, npy_intp count) {
    npy_intp dims[3];
    int nd = 0;
    if (count >= 0) dims[nd++] = count;
    dims[nd++] = f->out_rows[k];
    if (!f->out_vec[k]) dims[nd++] = f->out_cols[k];
    return PyArray_SimpleNew(nd, dims, NPY_DOUBLE);
}

/* Batch outputs. Several outputs share one new block (each a separate, non-overlapping array
 * viewing it): one large allocation instead of several keeps the first-touch page faults down,
 * which otherwise cost as much as the arithmetic for large batches. */
static int allocate_batch_outputs(const FunctionInfo* f, npy_intp count, PyObject** outs) {
    npy_intp total = 0, offset = 0;
    PyObject* block;
    int k;
    if (f->n_out == 1) {
        outs[0] = new_output(f, 0, count);
        return outs[0] == NULL ? -1 : 0;
    }
    for (k = 0; k < f->n_out; ++k) total += f->out_rows[k] * f->out_cols[k];
    block = PyArray_SimpleNew(1, (npy_intp[]){count * total}, NPY_DOUBLE);
    if (block == NULL) return -1;
    for (k = 0; k < f->n_out; ++k) {
        npy_intp dims[3] = {count, f->out_rows[k], f->out_cols[k]};
        int nd = f->out_vec[k] ? 2 : 3;
        double* data = (double*)PyArray_DATA((PyArrayObject*)block) + offset;
        offset += count * f->out_rows[k] * f->out_cols[k];
        outs[k] = PyArray_New(&PyArray_Type, nd, dims, NPY_DOUBLE, NULL, data, 0,
                              NPY_ARRAY_CARRAY, NULL);
        if (outs[k] == NULL) break;
        Py_INCREF(block);
        if (PyArray_SetBaseObject((PyArrayObject*)outs[k], block) < 0) {
            Py_DECREF(outs[k]);
            outs[k] = NULL;
            break;
        }
    }
    Py_DECREF(block);
    if (k < f->n_out) {
        while (k-- > 0) Py_CLEAR(outs[k]);
        return -1;
    }
    return 0;
}

static inline void transpose_into(double* dst, const double* src, npy_intp rows, npy_intp cols) {
    npy_intp r, c;
    for (r = 0; r < rows; ++r)
        for (c = 0; c < cols; ++c) dst[r * cols + c] = src[c * rows + r];
}

/* One output: the array itself; several: a named tuple (fields named after the outputs). */
static PyObject* pack_outputs(const FunctionObject* self, PyObject** outs) {
    const FunctionInfo* f = self->info;
    int k;
    PyObject* tuple;
    if (f->n_out == 1) return outs[0];
    tuple = PyStructSequence_New(self->result_type);
    if (tuple == NULL) {
        for (k = 0; k < f->n_out; ++k) Py_DECREF(outs[k]);
        return NULL;
    }
    for (k = 0; k < f->n_out; ++k) PyStructSequence_SET_ITEM(tuple, k, outs[k]);
    return tuple;
}

static PyObject* call_failed(const FunctionInfo* f, int status) {
    PyErr_Format(PyExc_RuntimeError, "%s: the generated function returned status %d", f->name,
                 status);
    return NULL;
}

/* ------------------------------------------------------------------------------------------ */
/* f(inputs...): one state.                                                                    */

static PyObject* function_vectorcall(PyObject* self, PyObject* const* args, size_t nargsf,
                                     PyObject* kwnames) {
    const FunctionInfo* f = ((FunctionObject*)self)->info;
    PyObject* given[ROBOTGEN_MAX_IN];
    PyArrayObject* owned[ROBOTGEN_MAX_IN] = {NULL};
    PyObject* outs[ROBOTGEN_MAX_OUT] = {NULL};
    const casadi_real* arg[ROBOTGEN_MAX_ARG] = {NULL};
    casadi_real* res[ROBOTGEN_MAX_RES] = {NULL};
    casadi_int iw[table->sz_iw];
    double work[table->sz_w + table->sz_scratch];   /* CasADi's work doubles, then scratch */
    casadi_real* w = work;
    double* scratch = work + table->sz_w;
    npy_intp offset = 0;
    PyObject* result = NULL;
    int i, k, status;

    if (collect_args(f, "", args, PyVectorcall_NARGS(nargsf), kwnames, given, NULL) < 0)
        return NULL;
    for (i = 0; i < f->n_in; ++i) {
        arg[i] = vector_input(f, i, given[i], &owned[i]);
        if (arg[i] == NULL) goto done;
    }
    for (k = 0; k < f->n_out; ++k) {
        outs[k] = new_output(f, k, -1);
        if (outs[k] == NULL) goto done;
        if (f->out_vec[k]) {
            res[k] = (double*)PyArray_DATA((PyArrayObject*)outs[k]);
        } else {
            res[k] = scratch + offset;
            offset += f->out_rows[k] * f->out_cols[k];
        }
    }
    status = f->fn(arg, res, iw, w, 0);
    if (status != 0) {
        call_failed(f, status);
        goto done;
    }
    for (k = 0; k < f->n_out; ++k)
        if (!f->out_vec[k])
            transpose_into((double*)PyArray_DATA((PyArrayObject*)outs[k]), res[k],
                           f->out_rows[k], f->out_cols[k]);
    result = pack_outputs((FunctionObject*)self, outs);
    for (k = 0; k < f->n_out; ++k) outs[k] = NULL;
done:
    for (k = 0; k < f->n_out; ++k) Py_XDECREF(outs[k]);
    for (i = 0; i < f->n_in; ++i) Py_XDECREF(owned[i]);
    return result;
}

/* ------------------------------------------------------------------------------------------ */
/* f.batch(inputs...): N states, one after another in each (N, size) input. With               */
/* ROBOTGEN_BATCH_THREADS > 1, large batches are split into contiguous ranges computed by up to  */
/* that many threads (the calling thread takes the first range).                               */

#define MIN_STATES_PER_THREAD 1000
#define MAX_THREADS 16

static int batch_threads = 1; /* set once in PyInit */

typedef struct {
    const FunctionInfo* f;
    const double* in_data[ROBOTGEN_MAX_IN];
    double* out_data[ROBOTGEN_MAX_OUT];
    npy_intp begin, end;
    int status;
} BatchRange;

static void batch_range(BatchRange* job) {
    const FunctionInfo* f = job->f;
    const casadi_real* arg[ROBOTGEN_MAX_ARG] = {NULL};
    casadi_real* res[ROBOTGEN_MAX_RES] = {NULL};
    casadi_int iw[table->sz_iw];
    double work[table->sz_w + table->sz_scratch];
    casadi_real* w = work;
    double* scratch = work + table->sz_w;
    npy_intp s;
    int i, k, status = 0;
    for (s = job->begin; s < job->end && status == 0; ++s) {
        npy_intp offset = 0;
        for (i = 0; i < f->n_in; ++i) arg[i] = job->in_data[i] + s * f->in_size[i];
        for (k = 0; k < f->n_out; ++k) {
            if (f->out_vec[k]) {
                res[k] = job->out_data[k] + s * f->out_rows[k];
            } else {
                res[k] = scratch + offset;
                offset += f->out_rows[k] * f->out_cols[k];
            }
        }
        status = f->fn(arg, res, iw, w, 0);
        for (k = 0; k < f->n_out; ++k)
            if (!f->out_vec[k])
                transpose_into(job->out_data[k] + s * f->out_rows[k] * f->out_cols[k], res[k],
                               f->out_rows[k], f->out_cols[k]);
    }
    job->status = status;
}

static void* batch_worker(void* job) {
    batch_range((BatchRange*)job);
    return NULL;
}

/* Runs without the GIL. A thread that cannot be started leaves its range to the caller. */
static int batch_run(const FunctionInfo* f, const double** in_data, double** out_data,
                     npy_intp count) {
    BatchRange jobs[MAX_THREADS];
    pthread_t tids[MAX_THREADS];
    int started[MAX_THREADS] = {0};
    int threads = batch_threads, t, i, k, status = 0;
    if (count / MIN_STATES_PER_THREAD < threads) threads = (int)(count / MIN_STATES_PER_THREAD);
    if (threads < 1) threads = 1;
    for (t = 0; t < threads; ++t) {
        jobs[t].f = f;
        for (i = 0; i < f->n_in; ++i) jobs[t].in_data[i] = in_data[i];
        for (k = 0; k < f->n_out; ++k) jobs[t].out_data[k] = out_data[k];
        jobs[t].begin = count * t / threads;
        jobs[t].end = count * (t + 1) / threads;
        jobs[t].status = 0;
    }
    for (t = 1; t < threads; ++t)
        started[t] = pthread_create(&tids[t], NULL, batch_worker, &jobs[t]) == 0;
    batch_range(&jobs[0]);
    for (t = 1; t < threads; ++t) {
        if (started[t]) pthread_join(tids[t], NULL);
        else batch_range(&jobs[t]);
    }
    for (t = 0; t < threads; ++t)
        if (jobs[t].status != 0) status = jobs[t].status;
    return status;
}

/* ROBOTGEN_BATCH_THREADS: unset or 1, one thread (the default: predictable next to other work,
 * and a 2-core machine shared with other processes gains nothing); N, up to N threads; "auto",
 * one per CPU this process may use. */
static int default_batch_threads(void) {
    const char* env = getenv("ROBOTGEN_BATCH_THREADS");
    long n = 1;
    if (env != NULL && strcmp(env, "auto") == 0) {
        n = 0;
#ifdef __linux__
        cpu_set_t set;
        if (sched_getaffinity(0, sizeof(set), &set) == 0) n = CPU_COUNT(&set);
#endif
        if (n <= 0) n = sysconf(_SC_NPROCESSORS_ONLN);
    } else if (env != NULL && *env != '\0') {
        n = strtol(env, NULL, 10);
    }
    if (n < 1) n = 1;
    if (n > MAX_THREADS) n = MAX_THREADS;
    return (int)n;
}

/* batch(..., out=...): the caller's arrays (one, or a tuple for several outputs), each float64,
 * C-contiguous, writeable, of shape (N, rows[, cols]), sharing no memory with the inputs. Reusing
 * them across calls saves the allocation and the first-touch page faults of fresh outputs. */
static int given_batch_outputs(const FunctionInfo* f, npy_intp count, PyObject* out,
                               PyArrayObject** in, PyObject** outs) {
    int k, i;
    if (f->n_out > 1 && !(PyTuple_Check(out) && PyTuple_GET_SIZE(out) == f->n_out)) {
        PyErr_Format(PyExc_TypeError, "%s.batch: out must be a tuple of %d arrays", f->name,
                     f->n_out);
        return -1;
    }
    for (k = 0; k < f->n_out; ++k) {
        PyObject* obj = f->n_out > 1 ? PyTuple_GET_ITEM(out, k) : out;
        PyArrayObject* a = (PyArrayObject*)obj;
        int nd = f->out_vec[k] ? 2 : 3;
        char* lo;
        char* hi;
        if (!PyArray_Check(obj) || PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISCARRAY(a)
            || PyArray_NDIM(a) != nd || PyArray_DIM(a, 0) != count
            || PyArray_DIM(a, 1) != f->out_rows[k] || (nd == 3 && PyArray_DIM(a, 2) != f->out_cols[k])) {
            char expected[96];
            if (nd == 2)
                PyOS_snprintf(expected, sizeof(expected), "(%ld, %ld)", (long)count,
                              (long)f->out_rows[k]);
            else
                PyOS_snprintf(expected, sizeof(expected), "(%ld, %ld, %ld)", (long)count,
                              (long)f->out_rows[k], (long)f->out_cols[k]);
            PyErr_Format(PyExc_ValueError, "%s.batch: out for %s must be a writeable C-contiguous "
                         "float64 array of shape %s", f->name, f->out_names[k], expected);
            while (k-- > 0) Py_CLEAR(outs[k]);
            return -1;
        }
        lo = (char*)PyArray_DATA(a);
        hi = lo + PyArray_NBYTES(a);
        for (i = 0; i < f->n_in; ++i) {
            char* ilo = (char*)PyArray_DATA(in[i]);
            char* ihi = ilo + PyArray_NBYTES(in[i]);
            if (lo < ihi && ilo < hi) {
                PyErr_Format(PyExc_ValueError, "%s.batch: out for %s shares memory with input %s",
                             f->name, f->out_names[k], f->in_names[i]);
                while (k-- > 0) Py_CLEAR(outs[k]);
                return -1;
            }
        }
        Py_INCREF(obj);
        outs[k] = obj;
    }
    return 0;
}

static PyObject* function_batch(PyObject* self, PyObject* const* args, Py_ssize_t nargs,
                                PyObject* kwnames) {
    const FunctionInfo* f = ((FunctionObject*)self)->info;
    PyObject* given[ROBOTGEN_MAX_IN];
    PyArrayObject* in[ROBOTGEN_MAX_IN] = {NULL};
    PyObject* outs[ROBOTGEN_MAX_OUT] = {NULL};
    const double* in_data[ROBOTGEN_MAX_IN];
    double* out_data[ROBOTGEN_MAX_OUT];
    npy_intp count = -1;
    PyObject* result = NULL;
    PyObject* out = NULL;
    int i, k, status = 0;

    if (collect_args(f, ".batch", args, nargs, kwnames, given, &out) < 0) return NULL;
    for (i = 0; i < f->n_in; ++i) {
        in[i] = as_float_array(given[i], f->name, ".batch");
        if (in[i] == NULL) goto done;
        if (i == 0 && PyArray_NDIM(in[i]) == 2) count = PyArray_DIM(in[i], 0);
        if (PyArray_NDIM(in[i]) != 2 || PyArray_DIM(in[i], 0) != count
            || PyArray_DIM(in[i], 1) != f->in_size[i]) {
            char expected[80];
            PyOS_snprintf(expected, sizeof(expected), "(N, %ld) with the same N",
                          (long)f->in_size[i]);
            shape_error(in[i], f->name, ".batch", f->in_names[i], expected);
            goto done;
        }
        in_data[i] = (const double*)PyArray_DATA(in[i]);
    }
    if (out != NULL && out != Py_None) {
        if (given_batch_outputs(f, count, out, (PyArrayObject**)in, outs) < 0) goto done;
    } else if (allocate_batch_outputs(f, count, outs) < 0) {
        goto done;
    }
    for (k = 0; k < f->n_out; ++k) out_data[k] = (double*)PyArray_DATA((PyArrayObject*)outs[k]);
    Py_BEGIN_ALLOW_THREADS
    status = batch_run(f, in_data, out_data, count);
    Py_END_ALLOW_THREADS
    if (status != 0) {
        call_failed(f, status);
        goto done;
    }
    result = pack_outputs((FunctionObject*)self, outs);
    for (k = 0; k < f->n_out; ++k) outs[k] = NULL;
done:
    for (k = 0; k < f->n_out; ++k) Py_XDECREF(outs[k]);
    for (i = 0; i < f->n_in; ++i) Py_XDECREF(in[i]);
    return result;
}

/* ------------------------------------------------------------------------------------------ */
/* The callable type: attributes name, doc, inputs, outputs (as the ctypes fallback has).      */

static PyObject* function_get_name(PyObject* self, void* closure) {
    return PyUnicode_FromString(((FunctionObject*)self)->info->name);
}

static PyObject* function_get_doc(PyObject* self, void* closure) {
    return PyUnicode_FromString(((FunctionObject*)self)->info->doc);
}

static PyObject* function_get_inputs(PyObject* self, void* closure) {
    const FunctionInfo* f = ((FunctionObject*)self)->info;
    PyObject* list = PyList_New(f->n_in);
    int i;
    if (list == NULL) return NULL;
    for (i = 0; i < f->n_in; ++i) {
        PyObject* item = Py_BuildValue("(sn)", f->in_names[i], (Py_ssize_t)f->in_size[i]);
        if (item == NULL) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, i, item);
    }
    return list;
}

static PyObject* function_get_outputs(PyObject* self, void* closure) {
    const FunctionInfo* f = ((FunctionObject*)self)->info;
    PyObject* list = PyList_New(f->n_out);
    int k;
    if (list == NULL) return NULL;
    for (k = 0; k < f->n_out; ++k) {
        PyObject* item = Py_BuildValue("(s(nn))", f->out_names[k], (Py_ssize_t)f->out_rows[k],
                                       (Py_ssize_t)f->out_cols[k]);
        if (item == NULL) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, k, item);
    }
    return list;
}

static PyObject* function_get_text_signature(PyObject* self, void* closure) {
    return PyUnicode_FromString(((FunctionObject*)self)->info->text_signature);
}

/* inspect.signature() and help() read __signature__ (an inspect.Signature) on callable objects. */
static PyObject* function_get_signature(PyObject* self, void* closure) {
    const FunctionInfo* f = ((FunctionObject*)self)->info;
    PyObject *inspect = NULL, *parameter = NULL, *kind = NULL, *params = NULL, *sig = NULL;
    int i;
    inspect = PyImport_ImportModule("inspect");
    if (inspect == NULL) goto done;
    parameter = PyObject_GetAttrString(inspect, "Parameter");
    if (parameter == NULL) goto done;
    kind = PyObject_GetAttrString(parameter, "POSITIONAL_OR_KEYWORD");
    if (kind == NULL) goto done;
    params = PyList_New(f->n_in);
    if (params == NULL) goto done;
    for (i = 0; i < f->n_in; ++i) {
        PyObject* p = PyObject_CallFunction(parameter, "sO", f->in_names[i], kind);
        if (p == NULL) goto done;
        PyList_SET_ITEM(params, i, p);
    }
    sig = PyObject_CallMethod(inspect, "Signature", "O", params);
done:
    Py_XDECREF(params);
    Py_XDECREF(kind);
    Py_XDECREF(parameter);
    Py_XDECREF(inspect);
    return sig;
}

static PyObject* function_repr(PyObject* self) {
    const FunctionInfo* f = ((FunctionObject*)self)->info;
    return PyUnicode_FromFormat("<compiled function %s.%s: %s>", f->robot, f->name, f->doc);
}

static PyGetSetDef function_getset[] = {
    {"name", function_get_name, NULL, "name of the function (e.g. \"M\")", NULL},
    {"doc", function_get_doc, NULL, "what the function computes", NULL},
    {"__doc__", function_get_doc, NULL, NULL, NULL},
    {"inputs", function_get_inputs, NULL, "[(name, size), ...]", NULL},
    {"outputs", function_get_outputs, NULL, "[(name, (rows, cols)), ...]", NULL},
    {"__text_signature__", function_get_text_signature, NULL, NULL, NULL},
    {"__signature__", function_get_signature, NULL, NULL, NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyMethodDef function_methods[] = {
    {"batch", (PyCFunction)(void (*)(void))function_batch, METH_FASTCALL | METH_KEYWORDS,
     "batch(inputs..., out=None): N states at once; inputs (N, size), outputs (N, rows[, cols]); "
     "out: preallocated outputs (an array, or a tuple of arrays) to write into and return."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject FunctionType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "robotgen.CompiledFunction",   /* <module>.CompiledFunction, set at init */
    .tp_basicsize = sizeof(FunctionObject),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_VECTORCALL,
    .tp_vectorcall_offset = offsetof(FunctionObject, vectorcall),
    .tp_call = PyVectorcall_Call,
    .tp_repr = function_repr,
    .tp_getset = function_getset,
    .tp_methods = function_methods,
};

/* ------------------------------------------------------------------------------------------ */
/* The module: constants and one callable per function of the table.                           */

/* The named tuple type of a function with several outputs, e.g. all -> (M, C, G, J, Jdot, T).
 * Made once per module at import; it lives as long as the process (like the module). */
static PyTypeObject* result_type(const char* robot, const FunctionInfo* f) {
    static char type_names[64][96];
    static int made = 0;
    PyStructSequence_Field* own;
    PyStructSequence_Desc desc;
    PyTypeObject* type;
    PyObject* names = NULL;
    int k;
    if (made >= 64) {
        PyErr_SetString(PyExc_RuntimeError, "too many multi-output functions");
        return NULL;
    }
    own = (PyStructSequence_Field*)PyMem_Calloc(f->n_out + 1, sizeof(PyStructSequence_Field));
    if (own == NULL) return (PyTypeObject*)PyErr_NoMemory();
    for (k = 0; k < f->n_out; ++k) {
        own[k].name = f->out_names[k];
        own[k].doc = NULL;
    }
    PyOS_snprintf(type_names[made], sizeof(type_names[made]), "%s.%s_result", robot, f->name);
    desc.name = type_names[made++];
    desc.doc = f->doc;
    desc.fields = own;
    desc.n_in_sequence = f->n_out;
    type = PyStructSequence_NewType(&desc);
    if (type == NULL) return NULL;
    /* _fields, as collections.namedtuple has: callers read the field names from it */
    names = PyTuple_New(f->n_out);
    if (names == NULL) goto fail;
    for (k = 0; k < f->n_out; ++k) {
        PyObject* name = PyUnicode_FromString(f->out_names[k]);
        if (name == NULL) goto fail;
        PyTuple_SET_ITEM(names, k, name);
    }
    if (PyObject_SetAttrString((PyObject*)type, "_fields", names) < 0) goto fail;
    Py_DECREF(names);
    return type;
fail:
    Py_XDECREF(names);
    Py_DECREF(type);
    return NULL;
}

/* What is wrong with the table, or NULL: every size a call indexes or puts on the stack is
 * within what the arrays above hold (the generator writes it so; a table that says otherwise
 * would overrun them). */
static const char* table_error(const robotgen_module* module) {
    int k, i;
    if (module->count < 1 || module->functions == NULL) return "no functions";
    if (module->sz_arg < 1 || module->sz_arg > ROBOTGEN_MAX_ARG || module->sz_res < 1
        || module->sz_res > ROBOTGEN_MAX_RES)
        return "argument or result pointers out of range";
    if (module->sz_iw < 1 || module->sz_iw > ROBOTGEN_MAX_WORK || module->sz_w < 1
        || module->sz_scratch < 1 || module->sz_w > ROBOTGEN_MAX_WORK - module->sz_scratch)
        return "work sizes out of range";
    for (k = 0; k < module->count; ++k) {
        const FunctionInfo* f = &module->functions[k];
        long scratch = 0;
        if (f->n_in < 1 || f->n_in > ROBOTGEN_MAX_IN || f->n_in > module->sz_arg
            || f->n_out < 1 || f->n_out > ROBOTGEN_MAX_OUT || f->n_out > module->sz_res)
            return "a function's inputs or outputs out of range";
        for (i = 0; i < f->n_in; ++i)
            if (f->in_size[i] < 1 || f->in_size[i] > ROBOTGEN_MAX_WORK) return "an input size";
        for (i = 0; i < f->n_out; ++i) {
            if (f->out_rows[i] < 1 || f->out_cols[i] < 1 || f->out_rows[i] > ROBOTGEN_MAX_WORK
                || f->out_cols[i] > ROBOTGEN_MAX_WORK || (f->out_vec[i] && f->out_cols[i] != 1))
                return "an output shape";
            if (!f->out_vec[i]) scratch += f->out_rows[i] * f->out_cols[i];
        }
        if (scratch > module->sz_scratch) return "scratch smaller than a function's matrices";
    }
    return NULL;
}

static PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, NULL, NULL, -1, NULL, NULL, NULL, NULL, NULL,
};

PyObject* robotgen_module_init(const robotgen_module* module) {
    static char type_name[160];
    const char* robot = module->robot;
    const char* problem = table_error(module);
    PyObject* m;
    int k;
    import_array1(NULL);
    if (problem != NULL) {
        PyErr_Format(PyExc_ImportError, "%s: invalid function table (%s); regenerate the build",
                     module->module, problem);
        return NULL;
    }
    table = module;
    batch_threads = default_batch_threads();
    PyOS_snprintf(type_name, sizeof(type_name), "%s.CompiledFunction", module->module);
    FunctionType.tp_name = type_name;
    if (PyType_Ready(&FunctionType) < 0) return NULL;
    module_def.m_name = module->module;
    module_def.m_doc = module->doc;
    m = PyModule_Create(&module_def);
    if (m == NULL) return NULL;
    if (PyModule_AddStringConstant(m, "ROBOT", robot) < 0
        || PyModule_AddIntConstant(m, "N_JOINTS", module->n_joints) < 0
        || PyModule_AddStringConstant(m, "BUILD_TAG", module->tag) < 0
        || PyModule_AddIntConstant(m, "BATCH_THREADS", batch_threads) < 0)
        goto fail;
    for (k = 0; k < module->count; ++k) {
        const FunctionInfo* f = &module->functions[k];
        FunctionObject* obj = PyObject_New(FunctionObject, &FunctionType);
        if (obj == NULL) goto fail;
        obj->vectorcall = function_vectorcall;
        obj->info = f;
        obj->result_type = NULL;
        if (f->n_out > 1 && (obj->result_type = result_type(robot, f)) == NULL) {
            Py_DECREF(obj);
            goto fail;
        }
        if (PyModule_AddObject(m, f->name, (PyObject*)obj) < 0) {
            Py_DECREF(obj);
            goto fail;
        }
    }
    return m;
fail:
    Py_DECREF(m);
    return NULL;
}
