"""Every archive carries Linux x86_64, Windows x86_64 and Linux aarch64 binaries (issue 14).

The expected folders come from the standards, not from the build: FMI 3.0 platform tuples (sec. 2.5.1.4.1);
FMI 2.0 ``linux64`` / ``win64`` for x86_64 and, for any other platform, the FMI 3.0 tuple (FMI 2.0.4 sec. 2.3).
Each binary's machine is read from its own ELF / PE header. The Windows DLLs must import only system DLLs
(read with the mingw objdump), call only ISO C functions of the C runtime (no POSIX-only call) and export the
same unprefixed FMI functions as the Linux library.
"""

from __future__ import annotations

import re
import struct
import subprocess
import zipfile
from pathlib import Path

import pytest
from conftest import MODELS, fmu_file

ELF_X86_64, ELF_AARCH64, PE_AMD64 = 62, 183, 0x8664
EXPECTED = {
    2: {"linux64": ("elf", ELF_X86_64, ".so"), "win64": ("pe", PE_AMD64, ".dll"),
        "aarch64-linux": ("elf", ELF_AARCH64, ".so")},
    3: {"x86_64-linux": ("elf", ELF_X86_64, ".so"), "x86_64-windows": ("pe", PE_AMD64, ".dll"),
        "aarch64-linux": ("elf", ELF_AARCH64, ".so")},
}
# What a DLL may import on a bare Windows: the kernel and the C runtime that ships with Windows.
SYSTEM_DLLS = re.compile(r"^(kernel32|msvcrt|ucrtbase|api-ms-win-crt-[a-z0-9-]+)\.dll$", re.IGNORECASE)
OBJDUMP_PE = "x86_64-w64-mingw32-objdump"
# ISO C (C11) library functions an FMU may take from the C runtime; names with a leading underscore are the
# runtime's own (mingw's startup and stdio use them). A POSIX-only call (strdup, fileno, getpid, ...) is neither.
ISO_C = set("""
abort abs atexit atof atoi atol atoll bsearch calloc div exit free getenv labs ldiv llabs lldiv malloc qsort
rand realloc srand strtod strtof strtol strtold strtoll strtoul strtoull system
clearerr fclose feof ferror fflush fgetc fgetpos fgets fopen fprintf fputc fputs fread freopen fscanf fseek
fsetpos ftell fwrite getc getchar perror printf putc putchar puts remove rename rewind scanf setbuf setvbuf
snprintf sprintf sscanf tmpfile tmpnam ungetc vfprintf vfscanf vprintf vscanf vsnprintf vsprintf vsscanf
memchr memcmp memcpy memmove memset strcat strchr strcmp strcoll strcpy strcspn strerror strlen strncat strncmp
strncpy strpbrk strrchr strspn strstr strtok strxfrm wcslen mbstowcs wcstombs mbtowc wctomb mblen
acos asin atan atan2 ceil cos cosh exp fabs floor fmod frexp ldexp log log10 modf pow sin sinh sqrt tan tanh
acosh asinh atanh cbrt copysign erf erfc exp2 expm1 fdim fma fmax fmin hypot ilogb lgamma llrint llround log1p
log2 logb lrint lround nan nearbyint nextafter remainder remquo rint round scalbn tgamma trunc
isalnum isalpha iscntrl isdigit isgraph islower isprint ispunct isspace isupper isxdigit tolower toupper
clock difftime gmtime localtime mktime strftime time localeconv setlocale signal raise longjmp setjmp
""".split())


def machine(blob: bytes) -> tuple[str, int]:
    """(format, machine) from an ELF or PE header."""
    if blob[:4] == b"\x7fELF":
        endian = "<" if blob[5] == 1 else ">"
        return "elf", struct.unpack_from(endian + "H", blob, 18)[0]
    if blob[:2] == b"MZ":
        pe = struct.unpack_from("<I", blob, 0x3C)[0]
        assert blob[pe:pe + 4] == b"PE\0\0", "MZ header without a PE signature"
        return "pe", struct.unpack_from("<H", blob, pe + 4)[0]
    raise AssertionError(f"neither ELF nor PE: {blob[:4]!r}")


def binaries(path: Path) -> dict[str, str]:
    """{folder under binaries/: file name} of an archive."""
    with zipfile.ZipFile(path) as z:
        out: dict[str, str] = {}
        for n in z.namelist():
            parts = n.split("/")
            if parts[0] == "binaries" and len(parts) == 3 and parts[2]:
                assert parts[1] not in out, f"{path.name}: two files in binaries/{parts[1]}"
                out[parts[1]] = parts[2]
        return out


def test_archive_carries_every_platform(any_fmu: tuple[str, int, Path]) -> None:
    name, version, path = any_fmu
    found = binaries(path)
    assert set(found) == set(EXPECTED[version]), f"{path.name}: binaries/ has {sorted(found)}"
    with zipfile.ZipFile(path) as z:
        for folder, (fmt, mach, ext) in EXPECTED[version].items():
            assert found[folder] == name + ext, f"{path.name}: binaries/{folder}/{found[folder]}"
            got = machine(z.read(f"binaries/{folder}/{found[folder]}"))
            assert got == (fmt, mach), f"{path.name}: binaries/{folder} is {got}, expected {(fmt, mach)}"


def objdump_pe(dll: Path) -> tuple[dict[str, list[str]], list[str]]:
    """({imported DLL: its imported functions}, exported symbol names) of a PE file."""
    res = subprocess.run([OBJDUMP_PE, "-p", str(dll)], capture_output=True, text=True, check=True)
    imports: dict[str, list[str]] = {}
    for block in res.stdout.split("DLL Name: ")[1:]:
        dll_name, _, rest = block.partition("\n")
        imports[dll_name.strip()] = re.findall(r"^\s+[0-9a-f]+\s+\d+\s+(\S+)$", rest.split("\n\n", 1)[0],
                                               re.MULTILINE)
    table = res.stdout.split("[Ordinal/Name Pointer] Table", 1)
    assert len(table) == 2, f"{dll.name}: no export table"
    exports = re.findall(r"^\s*\[\s*\d+\]\s+(\S+)\s*$", table[1].split("\n\n", 1)[0], re.MULTILINE)
    return imports, exports


def elf_exports(so: Path) -> list[str]:
    res = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True)
    return [line.split()[-1] for line in res.stdout.splitlines() if line.split()[1:2] == ["T"]]


@pytest.mark.parametrize("version", (2, 3))
def test_dlls_import_only_system_dlls_and_export_the_linux_functions(version: int, tmp_path: Path) -> None:
    win, lin = {2: ("win64", "linux64"), 3: ("x86_64-windows", "x86_64-linux")}[version]
    for name in MODELS:
        with zipfile.ZipFile(fmu_file(name, version)) as z:
            z.extract(f"binaries/{win}/{name}.dll", tmp_path)
            z.extract(f"binaries/{lin}/{name}.so", tmp_path)
        imports, exports = objdump_pe(tmp_path / "binaries" / win / f"{name}.dll")
        bad = [d for d in imports if not SYSTEM_DLLS.match(d)]
        assert not bad, f"{name} FMI {version} DLL imports non-system DLLs {bad} (all: {sorted(imports)})"
        crt = [f for d, fs in imports.items() if not d.lower().startswith("kernel32") for f in fs]
        assert crt, f"{name} FMI {version}: no C runtime import found (objdump format changed?)"
        posix = [f for f in crt if f not in ISO_C and not f.startswith("_")]
        assert not posix, f"{name} FMI {version} DLL calls C runtime functions outside ISO C: {posix}"
        assert exports, f"{name} FMI {version} DLL exports nothing"
        assert all(e.startswith(f"fmi{version}") for e in exports), f"{name}: prefixed or foreign exports {exports}"
        linux = elf_exports(tmp_path / "binaries" / lin / f"{name}.so")
        assert sorted(exports) == sorted(linux), f"{name} FMI {version}: DLL and .so export different functions"
        assert f"fmi{version}DoStep" in exports


def test_doc_page_lists_the_archive_platforms(any_fmu: tuple[str, int, Path]) -> None:
    _, version, path = any_fmu
    with zipfile.ZipFile(path) as z:
        page = z.read("documentation/index.html").decode()
    row = re.search(rf"<tr><td>FMI {version}\.0</td><td>(.*?)</td></tr>", page)
    assert row, f"{path.name}: documentation/index.html has no FMI {version}.0 platforms row"
    listed = set(re.findall(r"<code>binaries/([^<]+)</code>", row.group(1)))
    has = set(binaries(path))
    assert listed == has, f"{path.name}: page lists {sorted(listed)}, archive has {sorted(has)}"
