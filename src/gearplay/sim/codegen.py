"""How the engines' loops are compiled: one copy per controller spec, with its kernels inlined.

A loop of :mod:`gearplay.sim.driver` or :mod:`gearplay.sim.dopri5` is
written once, as a plain Python function that calls the controller through
module globals (``_k_supervise``, ``_k_law``, ``_k_post_sample``). For each
:class:`~gearplay.control.spec.ControllerSpec`, :func:`spec_copy` makes a copy
of the loop whose globals are that spec's kernels, and compiles it: a loop
contains only the controller it runs, and no kind is dispatched per sample.

Why inlined copies without reference counting (:func:`inline_clone`): each
call of a separately compiled numba function that takes arrays costs two
atomic reference-count updates per array argument at every level of the call
chain; for the paper controller that was ~10x the arithmetic of a sample
(docs/performance.md). So the kernels and the loop's small helpers are
compiled with ``forceinline=True`` and ``_nrt=False`` into the loop.
Consequences for kernel authors: per-sample kernels must not allocate
arrays (set ``GEARPLAY_ENGINE_PLAIN=1`` to run them as ordinary calls,
slower, if one has to).

Cache names. A built-in spec's loop is cached by numba under
``<loop>_<spec slug>_<contact slug>_<TAG>`` (:mod:`gearplay._jit`: TAG hashes the kernel
sources, so an edit of any kernel recompiles). A user's spec or contact model is cached the same
way, its slug carrying a hash of the source files of its kernels (:func:`spec_slug`,
:func:`contact_slug`): an edit of the user's file compiles anew.
"""

from __future__ import annotations

import os
import threading
import types as _pytypes

from gearplay._jit import JIT, OUT_OF_LINE, TAG, njit, typed_without_literals

PLAIN = os.environ.get("GEARPLAY_ENGINE_PLAIN", "") not in ("", "0")

__all__ = ["PLAIN", "per_spec", "inline_clone", "kernel_clones", "spec_copy", "spec_kernels", "specialize",
           "contact_bundle", "contact_kernels", "entry_memo", "source_hash", "spec_slug", "contact_slug",
           "estimator_kernel", "LoopEntry", "Pointer", "I64"]


def _code_names(code):
    names = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, _pytypes.CodeType):
            names |= _code_names(c)
    return names


def _is_dispatcher(obj) -> bool:
    if not JIT:
        return False
    from numba.core.dispatcher import Dispatcher

    return isinstance(obj, Dispatcher)


def _copy_function(py, g, qualname):
    """The Python function ``py`` with globals ``g`` and qualified name ``qualname``."""
    f2 = _pytypes.FunctionType(py.__code__, g, py.__name__, py.__defaults__, py.__closure__)
    f2.__qualname__ = qualname
    f2.__doc__ = py.__doc__
    return f2


def _identity(obj) -> str:
    """What a substituted global is, the same in every process: module and qualified name (plus the hash of
    its source file for a user's function), the wrapped function of a :class:`Pointer`, else ``repr``."""
    obj = getattr(obj, "fn", obj) if isinstance(obj, Pointer) else obj
    py = getattr(obj, "py_func", obj)
    if isinstance(py, _pytypes.FunctionType):
        mod = py.__module__ or ""
        return f"{mod}.{py.__qualname__}" + ("" if mod.startswith("gearplay.") else ":" + source_hash(py))
    return repr(obj)


_SUBS_TAGS: dict = {}


def _subs_tag(subs) -> str:
    """A short hash of a substitution set (:func:`inline_clone`'s ``subs``), for the names of the copies it reaches.

    numba names a compiled function's symbol after its qualified name and a per-process counter; a copy of one
    function under two substitution sets with one name could then meet, in a process that loads one loop from
    the disk cache and compiles another, a symbol of the same name and other code (numba issues 5128, 10486).
    Copies reaching different substitutions get different names; the same ones, the same name."""
    key = id(subs)
    hit = _SUBS_TAGS.get(key)
    if hit is None or hit[0] is not subs:
        import hashlib

        text = "\0".join(f"{k}={_identity(v)}" for k, v in sorted(subs.items()))
        hit = _SUBS_TAGS[key] = (subs, hashlib.sha1(text.encode()).hexdigest()[:10])
    return hit[1]


def _builtin(spec) -> bool:
    """True for gearplay's own kinds; a registered user's (or plugin's) spec is not built in: its cache
    names carry the hash of its sources, so two users' kinds of one name never share a cache entry."""
    from gearplay.control.registry import BUILTIN_KINDS, CONTROLLERS

    return spec.name in BUILTIN_KINDS and CONTROLLERS.get(spec.name) is spec


def per_spec(build):
    """``build(spec)`` memoized per controller spec, built under a lock (the threads of a batch).

    Building makes dispatchers only (compiling happens at their first call);
    the lock keeps two threads from making, and compiling, two copies. A
    built-in spec is keyed by its name, a user spec by its identity (kept
    alive by the memo).
    """
    built: dict = {}
    lock = threading.Lock()

    def get(spec):
        key = spec.name if _builtin(spec) else ("user", id(spec))
        with lock:
            if key not in built:
                built[key] = (spec, build(spec))
            return built[key][1]

    get.__doc__ = build.__doc__
    return get


def _clonable(obj) -> bool:
    """A numba function (or, without numba, a plain function of gearplay) whose globals a clone may rebind."""
    if JIT:
        return _is_dispatcher(obj)
    return isinstance(obj, _pytypes.FunctionType) and (obj.__module__ or "").startswith("gearplay.")


def inline_clone(fn, _memo=None, inline=True, subs=None):
    """A private copy of the numba function ``fn`` compiled for inlining without reference counting.

    The copy is compiled with ``forceinline=True`` (LLVM ``alwaysinline``)
    and ``_nrt=False``; it keeps its Python entry point (without one, numba
    crashed the process: a copy called from Python, and once a Ctrl-C during a
    compile); the numba functions it calls through module globals
    are replaced by such copies too, so the whole call tree is inlined into
    the caller with no reference counting left. Private copies (rather than
    flags inherited by ``fn`` itself) because a numba function keeps one
    compiled version per signature, whoever compiled it first. A copy that
    reaches none of ``subs`` is made once per process and shared by every
    loop, and cached on disk if it is one of gearplay's functions
    (:data:`_SHARED`); the others are compiled with the function that calls
    them, and cached inside it. ``fn`` itself is untouched.

    Parameters
    ----------
    fn : numba dispatcher
    _memo : dict, optional
        Copies made so far (one per (function, inline) pair); share it within one loop.
    inline : bool
        False: the copy itself is an ordinary (not inlined) call, still
        without reference counting, with its callees inlined into it -- for a
        kernel called from many places of a loop that runs it rarely enough:
        one copy of its code instead of one per call site (compile time).
    subs : dict, optional
        Globals rebound in every copied function that uses them (the
        controller kernels ``_k_supervise``, ``_k_law``, ``_k_post_sample``).
        The memo must then be one per ``subs``.

    With ``GEARPLAY_ENGINE_PLAIN`` the copies are ordinary numba functions
    (reference counting, no forced inlining); without numba
    (``GEARPLAY_NOJIT``) plain Python copies (with ``subs`` rebound).
    """
    subs = subs or {}
    if not _clonable(fn) or (not JIT and not subs):
        return fn
    if getattr(fn, "py_func", fn) in OUT_OF_LINE:
        inline = False
    memo = {} if _memo is None else _memo
    key = (fn, inline)
    if key in memo:
        return memo[key]
    py = fn.py_func if JIT else fn
    g = dict(py.__globals__)
    shared = True  # nothing of the loop's own (subs) below: one copy serves every loop of the process
    for name in _code_names(py.__code__):
        if name in subs:
            g[name] = subs[name]
            shared = False
        elif _clonable(g.get(name)):
            callee = g[name]
            g[name] = inline_clone(callee, memo, subs=subs)
            shared = shared and _SHARED.get((callee, True)) is g[name]
    if shared and key in _SHARED:
        out = _SHARED[key]
    else:
        # a shared copy of one of gearplay's own functions is cached on disk too (its whole tree is
        # gearplay's, so the tag in its name covers every source compiled into it)
        cached = shared and JIT and not PLAIN and bool(TAG) and py.__qualname__.endswith("_" + TAG)
        if cached:
            qualname = f"{py.__qualname__[:-len(TAG) - 1]}_{'i' if inline else 'o'}_{TAG}"
        else:  # a copy for this loop's substitutions: named after them
            qualname = py.__qualname__ if shared else f"{py.__qualname__}_s{_subs_tag(subs)}"
        f2 = _copy_function(py, g, qualname)
        if not JIT:
            out = f2
        else:
            import numba

            flags = {} if PLAIN else {"forceinline": inline, "_nrt": False}
            out = typed_without_literals(numba.njit(nogil=True, cache=cached, **flags)(f2))
        if shared:
            out = _SHARED.setdefault(key, out)
    memo[key] = out
    return out


# The copies that depend on no loop's substitutions (the chain, the reference, the propagator, a
# controller's kernels...), one per (function, inline) for the whole process: numba types and lowers
# each once, and every loop compiled later links the same code (a session that compiles several loops,
# the test suite's workers, compiles each helper once). gearplay's own are also cached on disk as
# ``<name>_i_<TAG>`` (inlined) / ``<name>_o_<TAG>``: numba keeps a cached function's IR for inlining
# into its callers, so another process compiles only a loop's own parts.
_SHARED: dict = {}


def kernel_clones(py, memo, calls=None, subs=None):
    """Globals for :func:`spec_copy` of ``py``: each numba function it calls, as an :func:`inline_clone`.

    ``calls`` maps a function to the copy to use instead (e.g. an
    ``inline=False`` clone); ``memo`` and ``subs`` as for :func:`inline_clone`
    (``subs`` are also bound directly).
    """
    calls = calls or {}
    subs = subs or {}
    py = getattr(py, "py_func", py)
    g = py.__globals__
    out = {name: calls.get(g[name]) or inline_clone(g[name], memo, subs=subs)
           for name in _code_names(py.__code__) if name not in subs and _clonable(g.get(name))}
    out.update({k: v for k, v in subs.items() if k in _code_names(py.__code__)})
    return out


@njit
def _post_without_log(C, CS, t, y, u, cmode, LOG):
    """A spec's six-argument ``post_sample`` as the loop calls it (``_k_post6``, bound per spec): LOG unread."""
    _k_post6(C, CS, t, y, u, cmode)


_k_post6 = None  # bound by spec_kernels


def spec_kernels(spec, memo):
    """``{"_k_supervise": ..., "_k_law": ..., "_k_post_sample": ...}``: the spec's kernels as a loop calls them.

    Inlined clones (:func:`inline_clone`); with ``GEARPLAY_ENGINE_PLAIN`` or
    without numba the kernels themselves. The loop calls ``_k_post_sample(C, CS, t, y, u, cmode, LOG)``
    with the record of the sample's own law call; a spec's ``post_sample`` without that argument
    (:attr:`~gearplay.control.spec.ControllerSpec.post_reads_log` False) is called through
    :func:`_post_without_log`.
    """
    sup, law, post = spec.kernels()
    if JIT and not PLAIN:
        sup, law, post = inline_clone(sup, memo), inline_clone(law, memo), inline_clone(post, memo)
    if not spec.post_reads_log:
        post = inline_clone(_post_without_log, {}, subs={"_k_post6": post})
    return {"_k_supervise": sup, "_k_law": law, "_k_post_sample": post}


def estimator_kernel(spec, memo):
    """``{"_k_estimate": ...}``: the spec's estimator kernel as the realistic loop calls it."""
    _, est = spec.estimator_parts()
    if PLAIN or not JIT:
        return {"_k_estimate": est}
    return {"_k_estimate": inline_clone(est, memo)}


def source_hash(*objs) -> str:
    """A short hash of the source files the (numba or Python) functions / modules ``objs`` are defined in.

    The cache name of a loop built around a user's controller or contact model carries it, so an
    edit of the user's file compiles anew (the package's own sources are in :data:`TAG`).
    """
    import hashlib
    import inspect

    h = hashlib.sha1()
    for o in objs:
        o = getattr(o, "py_func", o)
        try:
            path = inspect.getsourcefile(o) or inspect.getfile(o)
            with open(path, "rb") as fh:
                h.update(path.encode() + b"\0" + fh.read())
        except (TypeError, OSError):
            h.update(repr(o).encode())
    return h.hexdigest()[:10]


def specialize(fn, slug, overrides, cache=True, **flags):
    """A copy of the module-level function ``fn`` with globals ``overrides``, compiled as ``<name>_<slug>``.

    ``fn``: the plain Python function (or a dispatcher: its ``py_func``); compiled by
    :func:`gearplay._jit.njit` with ``flags`` and cached on disk under that name (with the
    package's source tag) unless ``cache`` is False. Without numba: the plain Python copy.
    """
    py = getattr(fn, "py_func", fn)
    name = py.__qualname__
    if TAG and name.endswith("_" + TAG):
        name = name[: -len(TAG) - 1]
    f2 = _copy_function(py, {**py.__globals__, **overrides}, f"{name}_{slug}")
    if not JIT:
        return f2
    flags["cache"] = bool(cache)
    return njit(**flags)(f2)


def spec_slug(spec) -> str:
    """The cache slug of a controller spec: its name, plus a hash of its kernels' sources for a user's spec."""
    if _builtin(spec):
        return spec.slug
    parts = [p for p in (spec.part(w) for w in ("supervise", "law", "post_sample")) if p is not None]
    return f"{spec.slug}_u{source_hash(*parts, *spec.estimator_parts())}"


def contact_slug(contact) -> str:
    """The cache slug of a contact model: its name, plus a hash of its module's source for a user's model."""
    from gearplay.model.contact import BUILTIN

    if contact.name in BUILTIN:
        return contact.slug
    return f"{contact.slug}_u{source_hash(contact.table())}"


def spec_copy(fn, spec, overrides, **flags):
    """:func:`specialize` of ``fn`` for controller ``spec`` (cached on disk, a user's spec included)."""
    return specialize(fn, spec_slug(spec), overrides, **flags)


def contact_kernels(contact, memo) -> dict:
    """``{"_c_<name>": ...}`` of a contact model's mode table: inlined clones (without NRT) and ``_c_N_LM``."""
    from gearplay.model.contact import TABLE

    table = contact.table()
    out = {"_c_N_LM": int(table.N_LM)}
    for name in TABLE:
        f = getattr(table, name)
        out["_c_" + name] = f if (PLAIN or not JIT) else inline_clone(f, memo)
    return out


_bundles: dict = {}
_bundle_lock = threading.Lock()


def contact_bundle(contact) -> dict:
    """The contact model's out-of-line parts, compiled once per model (shared by every loop, cached on disk):
    ``_c_advance``, ``_c_handle``, ``_c_ensure`` (:mod:`gearplay.sim.walk`), ``_c_initial``,
    ``_c_sample_start``, ``_c_bound_consts``, ``_c_reset`` (the table's own), plus the inlined ones of
    :func:`contact_kernels`; ``_p_advance``, ``_p_handle``, ``_p_ensure``, ``_p_initial``, ``_p_reset``:
    the same as :class:`Pointer` objects, which the loops call through their address."""
    key = contact_slug(contact)
    with _bundle_lock:
        if key in _bundles:
            return _bundles[key]
        from gearplay.sim import walk

        memo: dict = {}
        ck = contact_kernels(contact, memo)
        flags = {} if (PLAIN or not JIT) else {"_nrt": False}
        out = dict(ck)
        for name, fn in (("_c_advance", walk.advance), ("_c_handle", walk.handle), ("_c_ensure", walk.ensure)):
            out[name] = specialize(fn, key, kernel_clones(fn, memo, subs=ck), **flags)
        table = contact.table()
        for name in ("initial", "sample_start", "bound_consts", "reset"):
            fn = getattr(table, name)
            out["_c_" + name] = specialize(fn, key, kernel_clones(fn, memo), **flags)
        for name in ("advance", "handle", "ensure", "initial", "reset"):
            out["_p_" + name] = Pointer(out["_c_" + name])  # called by the loops through their address
        _bundles[key] = out
        return out


def entry_memo(build):
    """``build(spec, contact)`` memoized per (spec, contact model), built under a lock (the threads of a batch)."""
    built: dict = {}
    lock = threading.Lock()

    def get(spec, contact):
        key = (spec.name if _builtin(spec) else ("user", id(spec)), contact_slug(contact))
        with lock:
            if key not in built:
                built[key] = (spec, build(spec, contact))
            return built[key][1]

    get.__doc__ = build.__doc__
    return get


#: an int64 argument for :meth:`Pointer.typed` (numba types a Python int as int64)
I64 = 0


class Pointer:
    """A compiled function that a loop calls through its address: the call boundary numba does not link across.

    numba links the whole code of every function a loop calls into the loop's module and optimises
    and generates it again there (docs/performance.md): the contact model's walk (``advance``, its
    event location) was about 60 % of every loop's LLVM module, compiled again for every controller.
    Passed to the loop as an argument, a first-class function (numba's ``FunctionType``) is called
    through its C wrapper's address instead: it is compiled (or loaded from numba's disk cache) once
    per contact model, and the loop, still cached on disk, holds only the call. ``typed(*args)``
    gives the callable for the argument types of ``args`` (a numba ``WrapperAddressProtocol``);
    without numba, or with ``GEARPLAY_ENGINE_PLAIN``, the function itself.
    """

    __slots__ = ("fn", "_typed", "_lock")

    def __init__(self, fn):
        self.fn = fn
        self._typed: dict = {}
        self._lock = threading.Lock()

    def typed(self, *args):
        if PLAIN or not JIT:
            return self.fn
        key = tuple((a.dtype.char, a.ndim, a.flags.c_contiguous, a.flags.writeable) if hasattr(a, "flags")
                    else type(a) for a in args)  # cheaper than numba.typeof (7 us an argument)
        got = self._typed.get(key)
        if got is None:
            from numba import typeof

            with self._lock:
                got = self._typed.get(key)
                if got is None:
                    got = self._typed[key] = _address_of(self.fn, tuple(typeof(a) for a in args))
        return got


def _address_of(disp, argtys):
    """numba's first-class function for dispatcher ``disp`` compiled (or loaded from its cache) for ``argtys``."""
    from numba.experimental.function_type import WrapperAddressProtocol

    disp.compile(argtys)
    cres = disp.overloads[argtys]
    addr = cres.library.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name)
    sig = cres.signature

    class _Address(WrapperAddressProtocol):
        __slots__ = ()

        def __wrapper_address__(self):
            return addr

        def signature(self):
            return sig

    return _Address()


class LoopEntry:
    """A loop as Python calls it: ``entry(*args)`` is ``run(core, *consts, *args)``.

    ``core`` is the compiled loop (a numba dispatcher, cached on disk); ``run`` allocates a run's
    work arrays in Python and calls it.
    """

    __slots__ = ("core", "run", "consts")

    def __init__(self, core, run, *consts):
        self.core, self.run, self.consts = core, run, consts

    def __call__(self, *args):
        return self.run(self.core, *self.consts, *args)
