"""The parts of an MJCF: the files MuJoCo may open for it besides itself, read as MuJoCo
reads them, so that none is a FIFO, a device or an output of a command, and a sweep
records each one's hash.

The reader of an MJCF's parts (:func:`mjcf_files`) sees at least every file MuJoCo
will open, or refuses the MJCF, before MuJoCo opens anything, with a message that names
the file, why and what to do. It looks wherever MuJoCo may look (source: its
``IncludeXML``, ``ResolveFilePath`` and compiler): an ``<include>`` in the main file's
folder, else in the including file's; a ``<model>`` asset (an MJCF with its own
includes and assets) and the files of meshes, skins, height fields, textures and
flexcomps in the main file's folder, through each folder any ``<compiler meshdir
texturedir assetdir>`` gives, with or without the nearest include's folder, without
their path under ``strippath``; each name read as MuJoCo reads it (``x/..`` dropped as
text, ``\\`` a separator). It lists every existing place of each, recursively, all of
which must be regular files (a FIFO would block MuJoCo for good, a device be read),
the XML ones UTF-8. It refuses what MuJoCo's XML reader (tinyxml2) reads otherwise than
adsmc's (expat): a file expat cannot parse and tinyxml2 can (an undefined entity such
as ``&nbsp;``); a DOCTYPE (expat expands its entities, tinyxml2 does not); a file or
folder name with a tab or line break in its raw text (tinyxml2 keeps them, expat makes
them spaces) or a ':' (a resource scheme or an absolute path to MuJoCo); ``<INCLUDE>``
or ``<Compiler>`` in another case (MuJoCo gathers includes whatever the case, then
reads the model in lowercase only); a ``<model>`` asset not named ``*.xml`` (read by a
decoder) or not an MJCF.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import NamedTuple
from xml.parsers import expat

from ..errors import ModelError
from ..io import read_input
from .mujoco_bridge import import_mujoco

__all__ = ["check_utf8", "mjcf_files"]


def check_utf8(path: Path, data: bytes) -> None:
    """Refuse an MJCF part that is not UTF-8."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ModelError(f"{path}: not UTF-8 (byte {error.start}); adsmc reads MJCF files in UTF-8") from None


#: attributes that name files or folders, by element (MuJoCo's IncludeXML and xml_native_reader.cc)
_NAMED = {"include": ("file",), "model": ("file",), "mesh": ("file",), "skin": ("file",), "hfield": ("file",),
          "flexcomp": ("file",), "texture": ("file", "fileback", "filedown", "filefront", "fileleft", "fileright", "fileup"),
          "compiler": ("assetdir", "meshdir", "texturedir")}
#: elements whose files are assets (a <model> asset is an MJCF of its own)
_ASSETS = ("mesh", "skin", "hfield", "flexcomp", "texture")
#: elements MuJoCo's IncludeXML matches whatever their case, and the rest of its reader only in lowercase
_ANY_CASE = ("include", "compiler")
#: the most XML files (the MJCF, its includes and model assets, each place of each) adsmc reads for one MJCF
_MOST_PARTS = 1000
#: the start of a start tag, and one attribute of it with its raw value (of XML expat read: well-formed)
_TAG = re.compile(rb"<[^\s/>]+")
_ATTRIBUTE = re.compile(rb"\s+([^\s=]+)\s*=\s*(\"[^\"]*\"|'[^']*')")


class _Part(NamedTuple):
    """An XML file of an MJCF: where it is, the folder of the include that brought it
    ("" for a model file itself) and its elements as (tag, attributes, line)."""

    path: Path
    folder: str
    elements: list


def mjcf_files(path: Path) -> list:
    """The files MuJoCo may open for the MJCF ``path`` besides itself, as (label, path)
    pairs: each existing place where MuJoCo may look for each of its ``<include>``s and
    ``<model>`` assets (recursively) and for each file of their meshes, skins, height
    fields, textures and flexcomps (module doc), symlinks resolved, each file once and
    each label once (a sweep records each file by its label). A superset of what MuJoCo
    reads: the inputs no output may overwrite.

    Raises
    ------
    ModelError
        A part of it cannot be read as MuJoCo reads it, or is not a regular UTF-8 file,
        or there are more than :data:`_MOST_PARTS` (the message names the file and why).
    """
    path, found, read, strip = Path(path), {}, set(), False
    models = [(_folder(_reduce(str(path))), _Part(path, "", _read_part(path, "MJCF")))]  # MuJoCo's folder of each
    while models:
        base, first = models.pop(0)
        parts = _model_parts(first, base, path, found, read)
        compilers = [attributes for part in parts for tag, attributes, _ in part.elements if tag == "compiler"]
        # the main model's strippath may apply to a model asset's files, and the other way round
        strip = strip or any(attributes.get("strippath", "false") != "false" for attributes in compilers)
        folders = {kind: _compiler_folders(compilers, f"{kind}dir") for kind in ("mesh", "texture")}
        for part in parts:
            for tag, attributes, line in part.elements:
                for attribute in _NAMED[tag] if tag in _ASSETS else ():
                    if attributes.get(attribute):
                        kind = "texture" if tag == "texture" else "mesh"
                        for place in _places(base, part.folder, _reduce(attributes[attribute]), folders[kind], strip):
                            _found(found, place, f"an asset of {path.name}")
                if tag == "model" and attributes.get("file"):
                    models += _model_assets(_reduce(attributes["file"]), base, part, line, path, found, read)
    return _labelled(found)


def _model_parts(first: _Part, base: str, main: Path, found: dict, read: set) -> list:
    """The parts of one model of the MJCF ``main`` (itself or a ``<model>`` asset) in the
    folder ``base`` (MuJoCo's name of it), from its file ``first``: that, then each
    existing place of each include, recursively (:func:`_include_places`), each added to
    ``found``."""
    parts, pending = [], [first]
    while pending:
        part = pending.pop(0)
        parts.append(part)
        for tag, attributes, _ in part.elements:
            if tag != "include" or not attributes.get("file"):
                continue
            for place in _include_places(base, part.folder, _reduce(attributes["file"])):
                if _found(found, place, f"a file {main.name} includes") and _first_read(read, place, base, _folder(place), main):
                    real = Path(os.path.realpath(place))
                    pending.append(_Part(real, _folder(place), _read_part(real, f"{main.name} names a file,")))
    return parts


def _model_assets(name: str, base: str, part: _Part, line: int, main: Path, found: dict, read: set) -> list:
    """The models of a ``<model file=name>`` asset in ``part`` (at ``line``) of a model in
    the folder ``base``: (MuJoCo's folder of it, its file's part) for each existing place
    MuJoCo may read it from, each added to ``found``. MuJoCo resolves the name as an
    asset's in ``base`` and reads a name ending in ``.xml`` as an MJCF or a URDF, any other
    with a decoder.

    Raises
    ------
    ModelError
        The name does not end in ``.xml``, or the file is not an MJCF.
    """
    if not name.endswith(".xml"):
        raise ModelError(f"{part.path}, line {line}: <model file={_shown(name)}> is not named *.xml, so MuJoCo would read it with "
                         "a decoder whose files adsmc cannot follow; adsmc reads a model asset only as an MJCF named *.xml")
    models = []
    for place in _places(base, part.folder, name, ("",), strip=False):
        if _found(found, place, f"an asset of {main.name}") and _first_read(read, place, _folder(place), "", main):
            real = Path(os.path.realpath(place))
            elements = _read_part(real, f"{main.name} names a file,")
            if elements and elements[0][0] != "mujoco":
                raise ModelError(f"{real}: a <model> asset whose root element is <{elements[0][0]}>, not <mujoco>; adsmc reads "
                                 "a model asset only as an MJCF")
            models.append((_folder(place), _Part(real, "", elements)))
    return models


def _found(found: dict, place: str, label: str) -> bool:
    """Whether something is at ``place`` (as MuJoCo asks: it stats a file to find it);
    if so its file is added to ``found`` (real path: label), once."""
    if not os.path.exists(place):
        return False
    found.setdefault(Path(os.path.realpath(place)), label)
    return True


def _first_read(read: set, place: str, base: str, folder: str, main: Path) -> bool:
    """Whether the XML file at ``place`` is to be read now as a part of include folder
    ``folder`` in a model of the folder ``base``: not read so yet (a file is read again
    only as another part, whose includes and assets have other places).

    Raises
    ------
    ModelError
        More than :data:`_MOST_PARTS` files are read for ``main``.
    """
    key = (os.path.realpath(place), base, folder)
    if key in read:
        return False
    read.add(key)
    if len(read) > _MOST_PARTS:
        raise ModelError(f"{main}: MuJoCo may read more than {_MOST_PARTS} XML files for it through includes and model assets "
                         f"(an include cycle through a symlink?); adsmc follows at most {_MOST_PARTS}")
    return True


def _labelled(found: dict) -> list:
    """The (label, path) pairs of ``found``, a repeated label numbered: ``... (2)``."""
    pairs, seen = [], {}
    for named, label in found.items():
        seen[label] = seen.get(label, 0) + 1
        pairs.append((label if seen[label] == 1 else f"{label} ({seen[label]})", named))
    return pairs


def _include_places(base: str, folder: str, name: str) -> list:
    """Where MuJoCo's IncludeXML may open the include ``name`` written in a part that
    came through an include of the folder ``folder`` ("" in the model file), in a model
    of the folder ``base``: its ResolveFilePath keeps ``name`` if it is in ``base``, else
    prefixes ``folder``; that is opened in ``base``, or if it is not there, in ``base``
    then ``folder``. An absolute name as it is."""
    if _absolute(name):
        return [name]
    resolved = (name, _join(folder, name))
    return list(dict.fromkeys(place for named in resolved for place in (_join(base, named), _join(base, _join(folder, named)))))


def _places(base: str, folder: str, name: str, folders, strip: bool) -> list:
    """Where MuJoCo may open the file ``name`` of an asset written in a part of the
    include folder ``folder``, in a model of the folder ``base``: its ResolveFilePath
    keeps ``name`` if it finds it in the asset's compiler folder, else prefixes ``folder``
    (the nearest include's); the compiler opens that without its path under
    ``strippath`` (``strip``), in its own compiler folder (one of ``folders``), in
    ``base``. An absolute name (once prefixed) is opened as it is."""
    names = [name] if _absolute(name) else [name, _join(folder, name)]
    names += [_stripped(named) for named in names] if strip else []
    return list(dict.fromkeys(_join(base, _join(_reduce(compiler), named)) for compiler in folders for named in names))


def _compiler_folders(compilers: list, attribute: str) -> list:
    """Every compiler folder MuJoCo may look in for an asset that it looks for in
    ``attribute`` (``meshdir``, ``texturedir``) or else ``assetdir``, given the attributes
    of the model's ``<compiler>``s: its XML reader finds the file through the last value
    of either, its compiler opens it through the last ``<compiler>`` that sets either
    (the two may differ), and ``""`` (the model's folder) when none does."""
    return list(dict.fromkeys(["", *(c[a] for c in compilers for a in (attribute, "assetdir") if a in c)]))


def _absolute(name: str) -> bool:
    """Whether MuJoCo takes ``name`` for an absolute path."""
    return bool(_absolute_prefix(name))


def _absolute_prefix(name: str) -> str:
    """What makes ``name`` absolute to MuJoCo (FilePath::AbsPrefix): a leading separator,
    or all up to a ``:/`` or ``:\\`` anywhere; "" if nothing. (A resource provider's
    ``scheme:`` too, but a file name with ':' is refused first: :func:`_check_element`.)"""
    if name[:1] in ("/", "\\"):
        return name[:1]
    marks = [name.find(mark) for mark in (":/", ":\\") if mark in name]
    return name[: marks[0] + 2] if marks else ""


def _join(folder: str, name: str) -> str:
    """``name`` in ``folder`` as MuJoCo joins them (FilePath::Combine, PathReduce): an
    absolute ``name`` as it is."""
    if _absolute(name):
        return _reduce(name)
    return _reduce(folder + name if not folder or folder[-1] in "/\\" else f"{folder}/{name}")


def _reduce(name: str) -> str:
    """``name`` as MuJoCo's FilePath holds it (PathReduce): ``.`` dropped, ``x/..``
    dropped by the text alone (whether ``x`` exists or not, a symlink or not), ``\\`` a
    separator, written ``/``."""
    prefix = _absolute_prefix(name)
    parts, start = [], len(prefix)
    for i in range(start, len(name)):
        if name[i] in "/\\":
            part, start = name[start:i], i + 1
            if part == ".." and parts and parts[-1] != "..":
                parts.pop()
            elif part != ".":
                parts.append(part)
    return prefix + "/".join([*parts, name[start:]])


def _folder(name: str) -> str:
    """The folder of ``name`` as MuJoCo takes it (mju_getResourceDir): up to its last
    separator, ``""`` if it has none."""
    return name[: max(name.rfind("/"), name.rfind("\\")) + 1]


def _stripped(name: str) -> str:
    """``name`` without its path, as ``strippath`` makes it (mjuu_strippath)."""
    return name[max(name.rfind("/"), name.rfind("\\")) + 1:]


def _read_part(path: Path, what: str) -> list:
    """The elements of the XML file ``path`` (``what`` names it in messages) as (tag,
    attributes, line) in document order, read as MuJoCo's XML reader (tinyxml2) reads
    them; [] if neither reader can parse it (MuJoCo then stops there, and says why).

    Raises
    ------
    ModelError
        It is not a regular file or not UTF-8, or MuJoCo's reader could read it otherwise
        than adsmc's (expat; module doc).
    """
    data = read_input(path, what, ModelError)
    check_utf8(path, data)
    parser, elements = expat.ParserCreate(encoding="utf-8"), []  # UTF-8 whatever it declares, as tinyxml2

    def start(tag, attributes):
        elements.append((tag, attributes, parser.CurrentLineNumber, parser.CurrentByteIndex))

    def doctype(*_):
        raise ModelError(f"{path}, line {parser.CurrentLineNumber}: a DOCTYPE, whose entities adsmc's XML reader expands and "
                         "MuJoCo's does not (the two could read different file names); remove it")

    parser.StartElementHandler, parser.StartDoctypeDeclHandler = start, doctype
    try:
        parser.Parse(data, True)
    except expat.ExpatError as error:
        if _mujoco_cannot_parse(data):
            return []
        hint = ("write the character itself or a character reference (&#160; for &nbsp;)"
                if error.code == expat.errors.codes[expat.errors.XML_ERROR_UNDEFINED_ENTITY] else "make it well-formed XML")
        raise ModelError(f"{path}: adsmc's XML reader cannot read it ({error}) but MuJoCo's can, and would go on to open files "
                         f"adsmc does not see; {hint}") from None
    for tag, attributes, line, offset in elements:
        _check_element(f"{path}, line {line}", tag, attributes, data, offset)
    return [(tag, attributes, line) for tag, attributes, line, _ in elements]


def _check_element(where: str, tag: str, attributes: dict, data: bytes, offset: int) -> None:
    """Refuse an element (at byte ``offset`` of ``data``) that MuJoCo reads otherwise than
    adsmc: ``<INCLUDE>`` or ``<Compiler>`` in another case than lowercase, a name of a file
    or folder with ':' or, in its raw text, a tab or line break (module doc).

    Raises
    ------
    ModelError
        ``where`` names the file and line.
    """
    if tag.isascii() and tag.lower() in _ANY_CASE and tag != tag.lower():
        raise ModelError(f"{where}: MuJoCo reads <{tag}> as <{tag.lower()}> when it gathers the included files, and as an "
                         f"unknown element afterwards; write <{tag.lower()}>")
    named = [attribute for attribute in _NAMED.get(tag, ()) if attribute in attributes]
    raw = _raw_attributes(data, offset) if named else {}
    for attribute in named:
        if re.search(rb"[\t\n\r]", raw[attribute]):
            raise ModelError(f"{where}: <{tag} {attribute}={_shown(raw[attribute].decode())}> holds a tab or a line break, which "
                             "MuJoCo keeps in the name and adsmc's XML reader reads as a space; write the name on one line "
                             "(&#9; for a tab)")
        if ":" in attributes[attribute]:
            raise ModelError(f"{where}: <{tag} {attribute}={_shown(attributes[attribute])}> holds ':', which MuJoCo reads as a "
                             "resource scheme or an absolute path; name the file without ':'")


def _raw_attributes(data: bytes, offset: int) -> dict:
    """The attributes of the start tag at byte ``offset`` of the XML ``data`` (well-formed:
    expat read it) as their raw bytes between the quotes, before either reader turns
    references and white space into characters."""
    position, raw = _TAG.match(data, offset).end(), {}
    while match := _ATTRIBUTE.match(data, position):
        raw[match[1].decode()] = match[2][1:-1]
        position = match.end()
    return raw


def _mujoco_cannot_parse(data: bytes) -> bool:
    """Whether MuJoCo refuses to parse the XML ``data`` too: empty, or not XML to its
    reader (tinyxml2). Asked of a copy that opens nothing: each ``mujoco`` and ``robot``
    (any case) made ``qujoco`` and ``qobot``, so that its root is neither and MuJoCo stops
    once it has parsed it, before any include or asset; one letter for another in names
    and text alike, which tinyxml2 parses as it parses the file."""
    mujoco = import_mujoco("reading an MJCF")
    text = re.sub(r"(?i)m(?=ujoco)|r(?=obot)", lambda letter: "Q" if letter[0].isupper() else "q", data.decode("utf-8"))
    try:
        mujoco.MjModel.from_xml_string(text)
    except ValueError as error:
        return not data or str(error).startswith("XML parse error")
    return False


def _shown(text: str) -> str:
    """``text`` quoted for a message, cut after 100 characters."""
    return repr(text if len(text) <= 100 else text[:100] + "...")
