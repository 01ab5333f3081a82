# host_safety.py - a process that loaded our FMUs exits cleanly: pythonfmu 0.7.0's exit-time double release
"""The FMU binary pythonfmu 0.7.0 ships releases its interpreter handle twice at exit.

``PySlaveInstance.cpp`` keeps the handle as a global ``std::shared_ptr<PyState> pyState``
and adds ``__attribute__((destructor)) onLibraryUnload()``, which calls
``finalizePythonInterpreter()``, i.e. ``pyState = nullptr``.  At process exit glibc
first runs the ``__cxa_atexit`` handlers, among them the destructor of ``pyState``: the
control block (and the PyState in it) is freed.  ``_dl_fini`` then runs the library's
destructors, and ``onLibraryUnload`` assigns to the destroyed ``shared_ptr``: it
decrements the use count in the freed block (and, if that reads 1, calls a virtual
function through it and frees it again).  valgrind reports "Invalid read of size 4 in
finalizePythonInterpreter ... inside a block of size 128 free'd ... by
__run_exit_handlers".  The freed block is usually in the tcache, where the decrement
only damages a key; when it has gone to an unsorted or small bin, the word decremented
is the ``bk`` pointer, and the next malloc aborts with "corrupted double-linked list".
The library is never unloaded before exit (its GNU-unique symbols make it NODELETE), so
this happens once per FMU binary, at exit, in any host: fmpy, libcosim, a C program.

The static destructor alone already does what ``onLibraryUnload`` was for (release the
PyState, whose thread finalises an interpreter it started), so the fix is to make
``onLibraryUnload`` return at once: :func:`patched_binary` rewrites its ``jmp
finalizePythonInterpreter`` (after ``endbr64``) into ``ret``, after checking the symbol
and those bytes; :func:`patch_fmu` does it to an FMU's Linux binary, and the build does
it to every FMU.  A binary of another make is left as it is.
"""
import os
from pathlib import Path
import struct
import tempfile
from typing import Union
import zipfile

__all__ = ["patched_binary", "patch_fmu", "exit_destructor_state", "LINUX_BINARY"]

LINUX_BINARY = "binaries/linux64/"
SYMBOL = b"_ZN12_GLOBAL__N_115onLibraryUnloadEv"     # (anonymous namespace)::onLibraryUnload()
ENDBR64 = bytes.fromhex("f30f1efa")
JMP_REL32, RET, INT3 = 0xE9, 0xC3, 0xCC
_SHT_SYMTAB = 2


def _symbol_offset(data, name):
    """File offset of the code of symbol ``name`` in an x86-64 ELF shared object, or None."""
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        return None
    (_, _, machine, _, _, _, shoff, _, _, _, _, shentsize, shnum, _) = struct.unpack_from(
        "<16sHHIQQQIHHHHHH", data, 0)
    if machine != 62:                          # EM_X86_64
        return None
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)]
    for _, kind, _, _, offset, size, link, _, _, entsize in sections:
        if kind != _SHT_SYMTAB or not entsize:
            continue
        strtab = sections[link][4]
        for k in range(size // entsize):
            st_name, _, _, shndx, value, _ = struct.unpack_from("<IBBHQQ", data, offset + k * entsize)
            end = data.index(b"\0", strtab + st_name)
            if data[strtab + st_name:end] == name and 0 < shndx < len(sections):
                _, _, _, addr, sec_offset, _, _, _, _, _ = sections[shndx]
                return value - addr + sec_offset
    return None


def exit_destructor_state(data: bytes) -> str:
    """'patched', 'unpatched' (the double release is there) or 'unknown' (another binary)."""
    at = _symbol_offset(data, SYMBOL)
    if at is None:
        return "unknown"
    body = data[at + len(ENDBR64):] if data[at:at + len(ENDBR64)] == ENDBR64 else data[at:]
    if body[:5] == bytes([RET, INT3, INT3, INT3, INT3]):
        return "patched"
    return "unpatched" if body[0] == JMP_REL32 else "unknown"


def patched_binary(data: bytes) -> bytes:
    """The bytes of a pythonfmu FMU binary with ``onLibraryUnload`` made a plain return.

    Returns ``data`` unchanged if it is patched already or is not the binary described in
    the module docstring (no such symbol, or other code at it).
    """
    if exit_destructor_state(data) != "unpatched":
        return data
    at = _symbol_offset(data, SYMBOL)
    at += len(ENDBR64) if data[at:at + len(ENDBR64)] == ENDBR64 else 0
    return data[:at] + bytes([RET, INT3, INT3, INT3, INT3]) + data[at + 5:]


def patch_fmu(fmu_path: Union[str, os.PathLike]) -> bool:
    """Patch the Linux binary of the FMU at ``fmu_path`` in place; returns whether it is now safe.

    The archive is rewritten beside itself and renamed over it, every other member as it was.
    """
    fmu_path = Path(fmu_path)
    with zipfile.ZipFile(fmu_path) as z:
        members = [(info, z.read(info)) for info in z.infolist()]
    binaries = [i for i, (info, _) in enumerate(members)
                if info.filename.startswith(LINUX_BINARY) and info.filename.endswith(".so")]
    states = [exit_destructor_state(members[i][1]) for i in binaries]
    if not binaries or "unknown" in states:
        return False
    if all(s == "patched" for s in states):
        return True
    for i in binaries:
        members[i] = (members[i][0], patched_binary(members[i][1]))
    fd, tmp = tempfile.mkstemp(prefix=f".{fmu_path.name}.", dir=fmu_path.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w") as z:
            for info, data in members:
                z.writestr(info, data)
        os.replace(tmp, fmu_path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return True
