#!/usr/bin/env python3
"""Check that the hardware in hw/ keeps to the SystemC synthesizable subset.

Usage:
  check_synth_subset.py [--icsc] [HW_DIR]  check HW_DIR (default: hw/ beside this script); exit 1 on a violation
                                        (the ICSC rules I1-I8, I10 and I11 included; --icsc is accepted and changes nothing)
  check_synth_subset.py --self-test     plant each kind of violation in a copy of hw/ and check it is caught

The rules and their source (Accellera SystemC Synthesizable Subset, version 1.4 draft, 2016) are
listed in docs/hw.md. What is checked, by scope:

  whole files of hw/modules/   F1 no floating-point types or literals, no fixed-point types (sc_fixed,
                                  sc_ufixed, sc_fix, sc_ufix); F2 virtual functions only as members of
                                  module classes (ICSC resolves them at elaboration), never in records
                                  (payload structs) and no virtual inheritance; F3 no container,
                                  thread or I/O headers
  every SC_CTHREAD             C1 registered with reset_signal_is/async_reset_signal_is in the same
                                  constructor; C2 body = reset section, wait(), then while (true) { ... }
                                  whose body calls wait(); C3 wait() without an event argument
  every SC_METHOD              M1 never calls wait()
  process code                 the process bodies and every function they reach (in hw/modules and in
                               hw/datapath, followed through calls by name):
                               P1 no floating point; P2 no new/delete/malloc/free, no std containers,
                                  strings or std::function; P3 no throw/try/catch; P4 loops: for loops
                                  with a static bound (a literal or an ALL_CAPS constant in one conjunct of
                                  the condition), no while loops but a thread's main loop, no do/goto;
                                  P5 no recursion; P6 no static locals; P7 no I/O; P8 no reinterpret_cast
ICSC rules (what intel/systemc-compiler 1.7.6 rejected in hw/, each found by running it; failures since
every Fig. 3 block translates, docs/hw.md; in the files ICSC has not been run on, ICSC_PENDING, findings):
                               I1 no conditional operator choosing a record (`c ? hold_ : in.read()`);
                               I2 no list-initialised record (`return {a, b}`, `T{..}`);
                               I3 no local variable of a record that holds records (inner records);
                               I4 no static record constant (`constexpr Format R{..}`: R.frac_bits) in
                                  process code; I5 no address-of (`f(&x)`) in process code;
                               I6 no channel (sc_in/sc_out/sc_signal/link) of a record that holds records
                               I7 no channel of a record with an array field, no array or sc_vector of ports (ICSC
                                  makes them unpacked array ports and whole-array copies, which Yosys
                                  0.55 rejects; arrays sized by LANES are the multi-lane forms, whose
                                  1-lane specialisation is what synthesis gets)
                               I10 every parameter of a function named (ICSC 1.7.6 throws on an unnamed
                                  one it inlines: "SystemC-to-Verilog translation, ERROR", no message)
                               I8 no chained assignment `a = b = 0` (ICSC writes it in a reset section
                                  as `b <= 0; a <= b`: a gets the old b)
                               I11 no const local computed by a call (directly or through const locals)
                                  read in an expression of another call's argument (ICSC's internal
                                  fatal error "Function call or constructor in another call
                                  parameter"; a bare argument or a non-const local is fine)
                               I12 a CTHREAD's reset section reads no member variable it wrote there
                                  (ICSC: "Register variable cannot be read in reset section"; the RTL
                                  assigns the register with <=, so the read gets its old value: the
                                  decoder's bit counts from its stream registers were wrong so)
                               I14 no register array: a module's member array its process code writes
                                  (ICSC writes its next state as a whole-array copy, `x__next = x_;`,
                                  which Yosys 0.55 rejects: "Insufficient number of array indices").
                                  Scalars, or registers of an ICSC modular interface in an sc_vector
                                  (which ICSC writes element by element, docs/hw.md); code under
                                  `#ifndef __SC_TOOL__` (or a `#ifdef __SC_TOOL__`'s #else) is the
                                  simulation's and not checked; I14_PENDING: reported only
                               I13 no member array of a module of more than MEMBER_ARRAY_MAX elements
                                  (a RAM as flip-flops: ICSC's generation of the decoder with its
                                  4,096 x 2-word FIFO did not finish in 35 min; a memory macro, an
                                  ICSC black box, instead: fb_bank_ram.hpp, dec_fifo_ram.hpp)
Notes (reported, not failures): __int128 in reached datapath code (a wide integer: sc_bigint in an HLS
flow), __builtin_* calls (priority encoders).
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

KEYWORDS = {
    "if", "for", "while", "switch", "return", "sizeof", "catch", "alignof", "decltype", "static_assert",
    "wait", "defined", "operator", "new", "delete", "case", "do", "else", "typeid", "noexcept",
}
# functional casts look like calls: int32_t(x) is no call to ICSC (rule I11)
CAST_NAMES = {"int", "unsigned", "bool", "char", "long", "short", "size_t", "int8_t", "int16_t", "int32_t", "int64_t",
              "uint8_t", "uint16_t", "uint32_t", "uint64_t", "static_cast", "sc_uint", "sc_int", "sc_biguint", "sc_bigint"}
CONTAINERS = r"\bstd::(vector|map|multimap|unordered_map|unordered_set|set|multiset|list|deque|string|function|" \
             r"unique_ptr|shared_ptr|make_unique|make_shared|array|queue|stack)\b"
FLOAT_RE = re.compile(r"\b(float|double)\b|\bsc_(u?fixed|u?fix)\b")
FLOAT_LIT_RE = re.compile(r"(?<![\w.])(\d+\.\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|\d+[eE][+-]?\d+)[fFlL]?(?![\w.])")
BAD_HEADERS = re.compile(r"#\s*include\s*<(vector|map|unordered_map|unordered_set|set|list|deque|memory|functional|"
                         r"thread|mutex|atomic|iostream|fstream|cstdio|cstdlib|random|chrono)>")


def strip_code(text):
    """Comments and string/char literals replaced by spaces (line structure kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("".join("\n" if ch == "\n" else " " for ch in text[i:j]))
            i = j
        elif c == '"' or c == "'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (j - i - 1) + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def match_brace(s, i, open_ch="{", close_ch="}"):
    """Index just past the bracket matching s[i] == open_ch."""
    depth = 0
    for j in range(i, len(s)):
        if s[j] == open_ch:
            depth += 1
        elif s[j] == close_ch:
            depth -= 1
            if depth == 0:
                return j + 1
    return len(s)


def line_of(s, pos):
    return s.count("\n", 0, pos) + 1


FUNC_DEF_RE = re.compile(r"\b([A-Za-z_]\w*)\s*\(")


def function_defs(code):
    """name -> list of (body_start, body_end) of the function definitions in stripped code."""
    defs = {}
    for m in FUNC_DEF_RE.finditer(code):
        name = m.group(1)
        if name in KEYWORDS:
            continue
        # a definition's name follows a type, '&', '*', '>' or '::' (a call follows an operator)
        before = code[:m.start()].rstrip()
        if not re.search(r"(\w|>|&|\*|::|~)$", before) or re.search(r"\b(return|else|new|delete|throw|case)$", before):
            continue
        k = match_brace(code, m.end() - 1, "(", ")")
        k += re.match(r"(\s|\bconst\b|\bnoexcept\b|\boverride\b|\bfinal\b)*", code[k:]).end()
        if code.startswith(":", k) and not code.startswith("::", k):
            # constructor initializer list: the body is the first top-level '{' after a ')'
            depth, j = 0, k + 1
            while j < len(code):
                ch = code[j]
                if ch == "(":
                    depth += 1
                elif ch == ")":
                    depth -= 1
                elif ch == "{" and depth == 0 and code[:j].rstrip().endswith(")"):
                    break
                elif ch == ";" and depth == 0:
                    break
                j += 1
            k = j
        if k < len(code) and code[k] == "{":
            defs.setdefault(name, []).append((k, match_brace(code, k)))
    return defs


def class_spans(code):
    """(name, bases, head_start, body_open, body_end) of every struct/class definition."""
    out = []
    for m in re.finditer(r"\b(struct|class)\s+(\w+)\s*(final\s*)?(:[^;{()]*)?\{", code):
        body = m.end() - 1
        out.append((m.group(2), m.group(4) or "", m.start(), body, match_brace(code, body)))
    return out


def synth_only(code):
    """The code ICSC sees: the branches for the simulation only (`#ifndef __SC_TOOL__ ... #else/#endif`,
    and the #else of `#ifdef __SC_TOOL__`) blanked, line structure kept. Not nested conditionals."""
    out, skip, depth = [], False, 0
    for line in code.split("\n"):
        t = line.strip()
        if depth == 0 and re.match(r"#\s*(ifndef\s+__SC_TOOL__|if\s+!\s*defined\s*\(?\s*__SC_TOOL__)", t):
            depth, skip = 1, True
        elif depth == 0 and re.match(r"#\s*(ifdef\s+__SC_TOOL__|if\s+defined\s*\(?\s*__SC_TOOL__)", t):
            depth, skip = 1, False
        elif depth >= 1 and re.match(r"#\s*if", t):
            depth += 1
        elif depth == 1 and re.match(r"#\s*else\b", t):
            skip = not skip
        elif depth >= 1 and re.match(r"#\s*endif\b", t):
            depth -= 1
            if depth == 0:
                skip = False
        elif depth >= 1 and skip:
            line = " " * len(line)
        out.append(line)
    return "\n".join(out)


class _View:
    def __init__(self, code):
        self.code = code


class Source:
    def __init__(self, path, rel):
        self.path = path
        self.rel = rel
        with open(path, encoding="utf-8") as f:
            self.text = f.read()
        self.code = strip_code(self.text)
        self.defs = function_defs(self.code)


def calls_in(body):
    return {m.group(1) for m in FUNC_DEF_RE.finditer(body) if m.group(1) not in KEYWORDS}


def static_bound(cond):
    """A for-condition with one conjunct comparing against a literal or ALL_CAPS constant expression."""
    bound = r"(\(?\s*(\d+[uUlL]*|([A-Za-z_]\w*::)*[A-Z][A-Z0-9_]*|sizeof\s*\([^)]*\))\s*\)?(\s*[-+*/]\s*" \
            r"\(?\s*(\d+[uUlL]*|([A-Za-z_]\w*::)*[A-Z][A-Z0-9_]*)\s*\)?)*)"
    for part in split_top(cond, "&&"):
        p = part.strip()
        while p.startswith("(") and match_brace(p, 0, "(", ")") == len(p):
            p = p[1:-1].strip()
        if re.fullmatch(r"[A-Za-z_]\w*\s*(<|<=|>|>=|!=)\s*" + bound, p):
            return True
        if re.fullmatch(bound + r"\s*(<|<=|>|>=|!=)\s*[A-Za-z_]\w*", p):
            return True
    return False


def split_top(s, sep):
    parts, depth, cur, i = [], 0, [], 0
    while i < len(s):
        ch = s[i]
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if depth == 0 and s.startswith(sep, i):
            parts.append("".join(cur))
            cur = []
            i += len(sep)
            continue
        cur.append(ch)
        i += 1
    parts.append("".join(cur))
    return parts


def under_branch(body, pos):
    """Whether pos is under an if/else or a for loop (braced or not) inside body; a while loop (a
    thread's main loop) does not count."""
    st = max(body.rfind(";", 0, pos), body.rfind("{", 0, pos), body.rfind("}", 0, pos)) + 1
    if re.match(r"\s*(if|for|else)\b", body[st:pos]):
        return True
    depth = 0
    for j in range(pos - 1, -1, -1):
        ch = body[j]
        if ch == "}":
            depth += 1
        elif ch == "{":
            if depth > 0:
                depth -= 1
                continue
            before = body[:j].rstrip()
            if before.endswith("else"):
                return True
            if before.endswith(")"):
                d, k = 0, len(before) - 1
                while k >= 0:
                    if before[k] == ")":
                        d += 1
                    elif before[k] == "(":
                        d -= 1
                        if d == 0:
                            break
                    k -= 1
                if re.search(r"\b(if|for)\s*$", before[:k]):
                    return True
    return False


def top_level(body):
    """A class body with every brace group inside it emptied ('{}'): the field declarations stay,
    the member functions' bodies (their locals) go."""
    out, depth = [], 0
    for ch in body:
        if ch == "{":
            if depth == 0:
                out.append("{")
            depth += 1
        elif ch == "}":
            depth -= 1
            if depth == 0:
                out.append("}")
        elif depth == 0:
            out.append(ch)
    return "".join(out)


# Files of hw/modules that ICSC has not been run on yet (not in scripts/synth/blocks.cpp): their ICSC
# findings are reported, not failures. Every Fig. 3 block translates (docs/hw.md), so the rules
# are failures everywhere else.
# I8: a chained assignment `a = b = x` as a statement (after a statement start ; { } or a line start):
# ICSC writes it in a reset section as `b <= x; a <= b`, which gives a the old b.
CHAINED_RE = re.compile(r"(?:^|[;{}])\s*([A-Za-z_][\w.]*(?:\[[^\]=]*\])?)\s*=(?!=)\s*"
                        r"([A-Za-z_][\w.]*(?:\[[^\]=]*\])?)\s*=(?!=)", re.M)
# I10: a function definition (a return type or specifier, the name, the parameters, the body) and a
# parameter that is a type alone (`int`, `const T&`, `uint64_t*`).
PARAMS_DEF_RE = re.compile(r"\b[\w:>&*]+\s+[&*]*(\w+)\s*\(([^()]*)\)\s*(?:const\s*)?(?:override\s*)?\{")
UNNAMED_PARAM_RE = re.compile(r"(?:const\s+)?(?:unsigned\s+)?[\w:]+(?:<[^<>]*>)?(?:\s*const)?\s*[&*]*")
# (none since Top translates with zero errors, issue 14: docs/hw.md "`Top` through ICSC")
ICSC_PENDING = set()
# I13: most elements of a module's member array (the decoder's 64-triangle history, 576 words, is
# under it: flip-flops by design, read at two variable indices a clock; a register array, I14)
MEMBER_ARRAY_MAX = 1024
# Translated by ICSC, but the RTL not yet read by Yosys: I7 reported there, not failed (none since
# the writer's and the dispatcher's unit ports are plain at KMAX = 1, UnitPorts, and
# ReadbackBeat::word[] has scalars, w0..w3; Top's sc_vectors are of units and signals, not ports).
I7_PENDING = set()
# I14 (and I7's sc_vector ports) reported, not failed, in these module classes: their RTL is
# translated but not yet read by Yosys. None since the decoder's history is register cells
# (dec_hist_cell.hpp), the writer's registers scalars, records and a packed vector (fb_writer.hpp),
# the dispatcher's scalars and bit masks (dispatch.hpp), at K = 1; their K > 1 forms below.
I14_PENDING = set()
# I14: a per-unit register's K > 2 form (`xk_[KMAX]`, `xk_[NL]` beside the scalars `x_`, `x1_`:
# unit_get / unit_set, channels.hpp) is reported, not failed: synthesis at K = 1 takes the scalar, at
# K = 2 (dispatch_k2, fb_writer_k2, top_k2) the two scalars, and no design has K > 2 (the cycle
# model's Top, K set at elaboration, is not synthesised).
UNIT_ARRAY_DIMS = {"KMAX", "NL"}
# I8 reported, not failed, in these files (none since the stream decoder's datapath lost its chained
# assignments, issue 14 I11).
I8_PENDING = set()


class Checker:
    def __init__(self, hw_dir, icsc=False):
        self.hw_dir = hw_dir
        self.icsc_strict = icsc
        self.icsc_findings = []
        self.errors = []
        self.notes = []
        self.modules = []
        self.datapath = []
        for sub, lst in (("modules", self.modules), ("datapath", self.datapath)):
            d = os.path.join(hw_dir, sub)
            if not os.path.isdir(d):
                continue
            for name in sorted(os.listdir(d)):
                if name.endswith((".hpp", ".h", ".cpp", ".cc")):
                    lst.append(Source(os.path.join(d, name), os.path.join(sub, name)))

        # module classes: derived from sc_module, directly or through another module class of hw/modules
        spans = [c for src in self.modules for c in class_spans(src.code)]
        self.module_classes = set()
        grew = True
        while grew:
            grew = False
            for (name, bases, *_rest) in spans:
                if name in self.module_classes:
                    continue
                names = set(re.findall(r"\w+", bases))
                if "sc_module" in names or names & self.module_classes:
                    self.module_classes.add(name)
                    grew = True

        # records: the structs of hw/ that are not module classes; nested ones hold a record field
        rec_spans = [(src, c) for src in self.modules + self.datapath for c in class_spans(src.code)
                     if c[0] not in self.module_classes]
        self.records = {c[0] for (_, c) in rec_spans}
        self.nested = set()
        self.array_records = set()
        for (src, c) in rec_spans:
            body = top_level(src.code[c[3] + 1:c[4] - 1])  # fields only, not the member functions' locals
            for am in re.finditer(r"^\s*[\w:<>]+\s+[^;()]*?\w+\s*\[([^\]]*)\][^;()]*;", body, re.M):
                if "LANES" not in am.group(1):
                    self.array_records.add(c[0])
            for fm in re.finditer(r"^\s*(?:(?:dp|hw|ptp)::)*(\w+)(?:<[^<>;]*>)?\s+\w+\s*(\[[^\]]*\])*\s*(\{[^;]*\}|=[^;]*)?;",
                                  body, re.M):
                if fm.group(1) in self.records:
                    self.nested.add(c[0])
        self.static_records = set()
        for src in self.datapath + self.modules:
            for cm in re.finditer(r"\bconstexpr\s+(\w+)\s+(\w+)\s*\{", src.code):
                if cm.group(1) in self.records:
                    self.static_records.add(cm.group(2))
        self.record_ports = set()
        for src in self.modules:
            for pm in re.finditer(r"\bsc_core::sc_(?:in|out)<\s*(\w+)(?:<[^<>]*>)?\s*>\s+(\w+)", src.code):
                if pm.group(1) in self.records:
                    self.record_ports.add(pm.group(2))

    def icsc(self, src, pos, rule, msg, pending=False):
        e = "%s:%d: [%s] %s" % (src.rel, line_of(src.code, pos), rule, msg)
        if self.icsc_strict and src.rel not in ICSC_PENDING and not (rule == "I7" and src.rel in I7_PENDING) \
                and not (rule == "I8" and src.rel in I8_PENDING) and not (rule in ("I7", "I14") and pending):
            self.errors.append(e)
        elif e not in self.icsc_findings:
            self.icsc_findings.append(e)

    def check_icsc_files(self):
        for s in self.modules:
            for m in re.finditer(r"\b(?:sc_core::)?(sc_in|sc_out|sc_signal|link)<\s*(\w+)(?:<[^<>]*>)?\s*[,>]", s.code):
                if m.group(2) in self.nested:
                    self.icsc(s, m.start(), "I6", "%s<%s>: a channel of a record holding records (ICSC: \"No "
                              "declaration for channel record field\")" % (m.group(1), m.group(2)))

        for s in self.modules:
            for m in re.finditer(r"\b(?:sc_core::)?(sc_in|sc_out|sc_signal|link)<\s*(\w+)(?:<[^<>]*>)?\s*[,>]", s.code):
                if m.group(2) in self.array_records:
                    self.icsc(s, m.start(), "I7", "%s<%s>: a channel of a record with an array field (ICSC: an "
                              "unpacked array port; Yosys 0.55 reads none)" % (m.group(1), m.group(2)))
            for m in re.finditer(r"\b(?:sc_core::)?(sc_in|sc_out)<[^;()]*>\s+(\w+)\s*\[", s.code):
                self.icsc(s, m.start(), "I7", "%s array %s: an unpacked array port (Lanes<>, channels.hpp)" %
                          (m.group(1), m.group(2)))
            spans = [c for c in class_spans(s.code) if c[0] in self.module_classes]
            for m in re.finditer(r"\b(?:sc_core::)?sc_vector<\s*(?:sc_core::)?(sc_in|sc_out)<[^;()]*>\s*>\s*(\w+)", s.code):
                owner = [c[0] for c in spans if c[3] < m.start() < c[4]]
                self.icsc(s, m.start(), "I7", "sc_vector of %s %s: an unpacked array port (ICSC writes `%s[N]`; "
                          "Yosys 0.55: \"syntax error, unexpected '['\")" % (m.group(1), m.group(2), m.group(2)),
                          pending=bool(owner) and owner[0] in I14_PENDING)

        # I10: every parameter of a function definition named (ICSC throws on an unnamed one)
        for s in self.modules + self.datapath:
            for m in PARAMS_DEF_RE.finditer(s.code):
                if m.group(1) in KEYWORDS:
                    continue
                for prm in split_top(m.group(2), ","):
                    prm = prm.split("=")[0].strip()
                    if prm and prm != "void" and UNNAMED_PARAM_RE.fullmatch(prm):
                        self.icsc(s, m.start(1), "I10", "unnamed parameter '%s' of %s() (ICSC: an exception, "
                                  "\"SystemC-to-Verilog translation, ERROR\", no diagnostic)" % (prm, m.group(1)))

    def check_icsc_body(self, s, b0, body, where):
        for m in re.finditer(r"\?[^;?]*?:\s*([\w.]+?)(?:\[[^\]]*\])?\.read\s*\(\s*\)", body):
            if m.group(1) in self.record_ports:
                self.icsc(s, b0 + m.start(), "I1", "conditional operator choosing a record (%s.read()) %s" % (m.group(1), where))
        for m in re.finditer(r"\breturn\s*\{", body):
            self.icsc(s, b0 + m.start(), "I2", "list-initialised record returned %s" % where)
        for m in re.finditer(r"(?<![\w.])(?:(?:dp|hw|ptp)::)*(\w+)\s*\{[^;{}]*\}", body):
            if m.group(1) in self.records:
                self.icsc(s, b0 + m.start(), "I2", "list-initialised record %s{..} %s" % (m.group(1), where))
        for m in re.finditer(r"(?<![\w.:])(?:const\s+)?(?:(?:dp|hw|ptp)::)*(\w+)(?:<[^<>;()]*>)?\s+(\w+)\s*(?:;|=|\[)", body):
            if m.group(1) in self.nested:
                self.icsc(s, b0 + m.start(), "I3", "local %s %s holds records (ICSC: inner record) %s" % (m.group(1), m.group(2), where))
        for m in re.finditer(r"(?<![\w.:])(?:(?:dp|hw|ptp)::)?(\w+)\.\w+", body):
            if m.group(1) in self.static_records:
                self.icsc(s, b0 + m.start(), "I4", "static record constant %s %s" % (m.group(0), where))
        for m in re.finditer(r"[(,{]\s*&\s*[A-Za-z_][\w.\[\]]*", body):
            self.icsc(s, b0 + m.start(), "I5", "address-of '%s' %s" % (m.group(0)[1:].strip(), where))
        for m in CHAINED_RE.finditer(body):
            self.icsc(s, b0 + m.start(1), "I8", "chained assignment '%s = %s = ..' %s (ICSC: `b <= 0; a <= b` in a "
                      "reset section)" % (m.group(1), m.group(2), where))
        self.check_i11(s, b0, body, where)

    def check_i11(self, s, b0, body, where):
        # I11: a const local whose value comes from a call (directly, or through other const locals),
        # read inside an expression of another call's argument. ICSC evaluates such a local from its
        # initializer there (under a branch or loop) and stops with the internal fatal error "Function
        # call or constructor in another call parameter". A bare argument (`f(a)`) or a non-const
        # local is fine; so the checker flags the expression form wherever it is.
        tainted = set()
        for m in re.finditer(r"\bconst\s+(?:std::)?(int|unsigned|bool|size_t|u?int(?:8|16|32|64)_t)\s+(\w+)\s*=\s*([^;]*);",
                             body):
            init = m.group(3)
            calls = [c for c in FUNC_DEF_RE.findall(init) if c not in KEYWORDS and c not in CAST_NAMES and c != "read"]
            if calls or any(re.search(r"\b%s\b" % t, init) for t in tainted):
                tainted.add(m.group(2))
        if not tainted:
            return
        for m in FUNC_DEF_RE.finditer(body):
            if m.group(1) in KEYWORDS or m.group(1) in CAST_NAMES or not under_branch(body, m.start()):
                continue
            args = body[m.end():match_brace(body, m.end() - 1, "(", ")") - 1]
            for a in split_top(args, ","):
                a = a.strip()
                if re.fullmatch(r"[\w.]*", a):
                    continue
                while True:  # a nested call's arguments are that call's own (checked where it is met)
                    b = re.sub(r"\b\w+\s*(<[^<>()]*>)?\s*\([^()]*\)", "C", a)
                    if b == a:
                        break
                    a = b
                hit = [t for t in tainted if re.search(r"(?<![\w.])%s\b" % t, a)]
                if hit:
                    self.icsc(s, b0 + m.start(), "I11", "%s(.. %s ..): const local '%s' from a call, read in an argument "
                              "expression (ICSC: \"Function call or constructor in another call parameter\"; pass a "
                              "local, or make it non-const) %s" % (m.group(1), a, hit[0], where))

    def err(self, src, pos, rule, msg):
        self.errors.append("%s:%d: [%s] %s" % (src.rel, line_of(src.code, pos), rule, msg))

    def note(self, src, pos, msg):
        n = "%s:%d: note: %s" % (src.rel, line_of(src.code, pos), msg)
        if n not in self.notes:
            self.notes.append(n)

    # ---- whole files of hw/modules ----------------------------------------------------------
    def check_files(self):
        for s in self.modules:
            for m in FLOAT_RE.finditer(s.code):
                self.err(s, m.start(), "F1", "floating-point or fixed-point type '%s'" % m.group(0))
            for m in FLOAT_LIT_RE.finditer(s.code):
                self.err(s, m.start(), "F1", "floating-point literal '%s'" % m.group(0))
            classes = class_spans(s.code)
            for m in re.finditer(r"\bvirtual\b", s.code):
                head = [c for c in classes if c[2] <= m.start() < c[3]]
                if head:
                    self.err(s, m.start(), "F2", "virtual inheritance in the bases of '%s'" % head[0][0])
                    continue
                inside = [c for c in classes if c[3] < m.start() < c[4]]
                owner = min(inside, key=lambda c: c[4] - c[3]) if inside else None
                if owner is None or owner[0] not in self.module_classes:
                    self.err(s, m.start(), "F2", "virtual function outside a module class (in %s): ICSC supports "
                             "virtual calls in modules only" % (("record '%s'" % owner[0]) if owner else "no class"))
            for m in BAD_HEADERS.finditer(s.text):
                self.err(s, m.start(), "F3", "header <%s> (containers, threads, I/O) in hardware code" % m.group(1))

    # ---- processes -------------------------------------------------------------------------------
    def processes(self):
        found = []  # (src, kind, name, ctor_span)
        for s in self.modules:
            for m in re.finditer(r"\b(SC_CTHREAD|SC_METHOD|SC_THREAD)\s*\(\s*(\w+)", s.code):
                found.append((s, m.group(1), m.group(2), m.start()))
        return found

    def find_body(self, name, prefer=None):
        """All definitions of `name`: in `prefer` first, then hw/modules, then hw/datapath."""
        hits = []
        pools = ([prefer] if prefer else []) + self.modules + self.datapath
        seen = set()
        for s in pools:
            if s is None or s.rel in seen:
                continue
            seen.add(s.rel)
            for span in s.defs.get(name, []):
                hits.append((s, span))
        return hits

    def check_cthread_shape(self, s, name, reg_pos):
        # C1: reset_signal_is in the same constructor (the enclosing brace block of the registration)
        depth, start = 0, reg_pos
        while start > 0:
            start -= 1
            if s.code[start] == "}":
                depth += 1
            elif s.code[start] == "{":
                if depth == 0:
                    break
                depth -= 1
        end = match_brace(s.code, start)
        ctor = s.code[start:end]
        after = s.code[reg_pos:end]
        nxt = re.search(r"\bSC_(CTHREAD|METHOD|THREAD)\b", after[10:])
        scope = after[: nxt.start() + 10] if nxt else after
        if not re.search(r"\b(async_)?reset_signal_is\s*\(", scope):
            self.err(s, reg_pos, "C1", "SC_CTHREAD %s has no reset_signal_is/async_reset_signal_is" % name)
        bodies = [b for b in s.defs.get(name, [])]
        if not bodies:
            self.err(s, reg_pos, "C2", "SC_CTHREAD %s: body not found in this file" % name)
            return
        for (b0, b1) in bodies:
            body = s.code[b0:b1]
            m = re.search(r"\bwhile\s*\(\s*(true|1)\s*\)\s*\{", body)
            if not m:
                self.err(s, b0, "C2", "SC_CTHREAD %s: no while (true) main loop" % name)
                continue
            if not re.search(r"\bwait\s*\(", body[: m.start()]):
                self.err(s, b0 + m.start(), "C2", "SC_CTHREAD %s: no wait() closing the reset section" % name)
            loop_end = match_brace(body, m.end() - 1)
            if not re.search(r"\bwait\s*\(", body[m.end():loop_end]):
                self.err(s, b0 + m.start(), "C2", "SC_CTHREAD %s: main loop without wait()" % name)
            for w in re.finditer(r"\bwait\s*\(([^)]*)\)", body):
                if w.group(1).strip() and not re.fullmatch(r"\d+", w.group(1).strip()):
                    self.err(s, b0 + w.start(), "C3", "SC_CTHREAD %s: wait(%s) on something other than the clock"
                             % (name, w.group(1).strip()))
            self.check_reset_reads(s, b0 + 1, body[1: m.start()], name)

    def member_vars(self, s, pos):
        """The data members (not channels, not modules) of the innermost class of s around pos, with
        their array dimensions (the text inside each [...])."""
        inside = [c for c in class_spans(s.code) if c[3] < pos < c[4]]
        if not inside:
            return {}
        c = min(inside, key=lambda c: c[4] - c[3])
        out = {}
        for st in top_level(s.code[c[3] + 1:c[4] - 1]).split(";"):
            st = re.sub(r"^\s*(public|private|protected)\s*:", "", st.strip())
            if not st or "(" in st or re.match(r"(using|typedef|enum|friend|template|static|struct|class)\b", st) \
                    or re.search(r"\b(sc_in|sc_out|sc_signal|sc_vector|link|sc_clock)\b", st):
                continue
            st = re.sub(r"\{[^{}]*\}", "", st).strip()
            if not st or "}" in st:
                continue
            for k, part in enumerate(split_top(st, ",")):
                part = part.split("=")[0]
                dims = re.findall(r"\[([^\]]*)\]", part)
                words = re.findall(r"[A-Za-z_]\w*", re.sub(r"\[[^\]]*\]", "", part))
                if words and (k > 0 or len(words) > 1):
                    out[words[-1]] = dims
        return out

    def check_reset_reads(self, s, b0, reset, name):
        # I12: a member written in the reset section and read after it there (the RTL's <= gives the old value)
        members = self.member_vars(s, b0)
        stmts = split_top(reset, ";")
        offs, o = [], 0
        for st in stmts:
            offs.append(o)
            o += len(st) + 1
        for mv in members:
            written = None
            for i, st in enumerate(stmts):
                occ = list(re.finditer(r"(?<![\w.])%s\b" % re.escape(mv), st))
                if not occ:
                    continue
                if written is None:
                    for m in occ:
                        after = st[m.end():]
                        if re.match(r"(\s*\[[^\]]*\])*\s*(=(?!=)|\+=|-=|\+\+|--|\.\s*\w+\s*\()", after) or \
                                re.search(r"(\+\+|--)\s*$", st[:m.start()]) or re.search(r"[(,]\s*$", st[:m.start()]):
                            written = i
                            break
                    continue
                for m in occ:
                    after = st[m.end():]
                    if re.match(r"(\s*\[[^\]]*\])*\s*=(?!=)", after):
                        continue  # written again
                    self.icsc(s, b0 + offs[i] + m.start(), "I12", "%s: member '%s' written in the reset section and "
                              "read there after (ICSC: \"Register variable cannot be read in reset section\"; the "
                              "RTL's <= gives the old value): read a local" % (name, mv))
                    break

    def check_member_arrays(self):
        # I13: a module's member array of more than MEMBER_ARRAY_MAX elements (flip-flops for a RAM)
        consts = {}
        for src in self.datapath + self.modules:
            for cm in re.finditer(r"\bconstexpr\s+(?:int|unsigned|uint32_t|int32_t|uint64_t|size_t)\s+([A-Z][A-Z0-9_]*)"
                                  r"\s*=\s*([^;]*);", src.code):
                consts[cm.group(1)] = cm.group(2)

        def value(expr, depth=0):
            e = re.sub(r"\b(?:(?:dp|hw|ptp)::)+", "", expr)
            e = re.sub(r"\b(u?int(?:32|64)_t|size_t|int|unsigned)\s*\(", "(", e)
            e = re.sub(r"(\d+)[uUlL]+\b", r"\1", e)
            for cn in re.findall(r"\b[A-Z][A-Z0-9_]*\b", e):
                if cn not in consts or depth > 8:
                    return None
                v = value(consts[cn], depth + 1)
                if v is None:
                    return None
                e = re.sub(r"\b%s\b" % cn, "(%d)" % v, e)
            if not re.fullmatch(r"[\d\s()+\-*/<>]*", e):
                return None
            try:
                return int(eval(e.replace("/", "//")))
            except Exception:
                return None

        for s in self.modules:
            for c in class_spans(s.code):
                if c[0] not in self.module_classes:
                    continue
                for mv, dims in self.member_vars(s, c[3] + 1).items():
                    vals = [value(d) for d in dims]
                    if not dims or any(v is None for v in vals):
                        continue
                    n = 1
                    for v in vals:
                        n *= v
                    if n > MEMBER_ARRAY_MAX:
                        pos = s.code.find(mv, c[3])
                        self.icsc(s, pos, "I13", "%s::%s: a member array of %d elements (flip-flops; ICSC's "
                                  "generation takes hours): a memory macro, an ICSC black box (fb_bank_ram.hpp)"
                                  % (c[0], mv, n))

    def check_register_arrays(self):
        # I14: a module's member array written by its code (a register array: ICSC copies it whole)
        for s in self.modules:
            view = _View(synth_only(s.code))
            for c in class_spans(view.code):
                if c[0] not in self.module_classes:
                    continue
                body = view.code[c[3] + 1:c[4] - 1]
                for rm in re.finditer(r"^\s*(?:(?:dp|hw|ptp)::)*(\w+)\s+(\w+)\s*(?:=[^;]*|\{[^;]*\})?;",
                                      top_level(body), re.M):
                    if rm.group(1) in self.array_records:
                        self.icsc(s, c[3] + 1 + body.find(rm.group(0).strip()), "I14",
                                  "%s::%s: a register record with an array field (%s; ICSC copies the array "
                                  "whole, which Yosys 0.55 rejects)" % (c[0], rm.group(2), rm.group(1)),
                                  pending=c[0] in I14_PENDING)
                for mv, dims in self.member_vars(view, c[3] + 1).items():
                    if not dims:
                        continue
                    w = re.search(r"(\+\+|--)\s*\b%s\s*\[|\b%s\s*(\[[^\]]*\]\s*)+(\+\+|--|[-+*/%%&|^]?=(?!=)|<<=|>>=)"
                                  % (mv, mv), body)
                    if w:
                        unit_form = all(d.strip() in UNIT_ARRAY_DIMS for d in dims)
                        self.icsc(s, c[3] + 1 + w.start(), "I14", "%s::%s: a register array (written by the process; "
                                  "ICSC copies it whole, `%s_next = %s;`, which Yosys 0.55 rejects): scalars, or the "
                                  "registers of an sc_vector of modular interfaces (docs/hw.md, I14)%s"
                                  % (c[0], mv, mv, mv, "; the K > 2 form of a per-unit register" if unit_form else ""),
                                  pending=c[0] in I14_PENDING or unit_form)

    def check_process_code(self):
        todo = []
        for (s, kind, name, pos) in self.processes():
            if kind == "SC_CTHREAD":
                self.check_cthread_shape(s, name, pos)
            bodies = self.find_body(name, s)
            if kind == "SC_METHOD":
                for (bs, (b0, b1)) in bodies:
                    if re.search(r"\bwait\s*\(", bs.code[b0:b1]):
                        self.err(bs, b0, "M1", "SC_METHOD %s calls wait()" % name)
            for (bs, span) in bodies:
                todo.append((bs, span, name, kind == "SC_CTHREAD" or kind == "SC_THREAD"))
        done = set()
        while todo:
            s, (b0, b1), name, is_thread = todo.pop()
            key = (s.rel, b0)
            if key in done:
                continue
            done.add(key)
            body = s.code[b0:b1]
            self.check_body(s, b0, body, name, is_thread)
            for callee in calls_in(body):
                if callee == name and len(self.find_body(name, s)) == 1:
                    self.err(s, b0, "P5", "%s calls itself (recursion)" % name)
                    continue
                for (cs, span) in self.find_body(callee, s):
                    if callee == name and (cs.rel, span[0]) == key:
                        continue
                    todo.append((cs, span, callee, False))

    def check_body(self, s, b0, body, name, is_thread):
        where = "in %s (process code)" % name
        self.check_icsc_body(s, b0, body, where)
        for m in FLOAT_RE.finditer(body):
            self.err(s, b0 + m.start(), "P1", "floating point '%s' %s" % (m.group(0), where))
        for m in FLOAT_LIT_RE.finditer(body):
            self.err(s, b0 + m.start(), "P1", "floating-point literal '%s' %s" % (m.group(0), where))
        for m in re.finditer(r"\b(new|delete|malloc|calloc|realloc|free)\b", body):
            self.err(s, b0 + m.start(), "P2", "allocation '%s' %s" % (m.group(1), where))
        for m in re.finditer(CONTAINERS, body):
            self.err(s, b0 + m.start(), "P2", "'%s' %s" % (m.group(0), where))
        for m in re.finditer(r"\.\s*(push_back|emplace_back|emplace|insert|resize|reserve)\s*\(", body):
            self.err(s, b0 + m.start(), "P2", "container operation '%s' %s" % (m.group(1), where))
        for m in re.finditer(r"\b(throw|try|catch)\b", body):
            self.err(s, b0 + m.start(), "P3", "exception '%s' %s" % (m.group(1), where))
        for m in re.finditer(r"\b(printf|fprintf|puts|fopen|std::cout|std::cerr|std::clog|cout|cerr)\b", body):
            self.err(s, b0 + m.start(), "P7", "I/O '%s' %s" % (m.group(1), where))
        for m in re.finditer(r"\breinterpret_cast\b", body):
            self.err(s, b0 + m.start(), "P8", "reinterpret_cast %s" % where)
        for m in re.finditer(r"(^|[;{}]\s*)static\b", body):
            self.err(s, b0 + m.start(), "P6", "static local %s" % where)
        for m in re.finditer(r"\b(do)\s*\{", body):
            self.err(s, b0 + m.start(), "P4", "do-while loop %s" % where)
        for m in re.finditer(r"\bgoto\b", body):
            self.err(s, b0 + m.start(), "P4", "goto %s" % where)
        main_loop = None
        if is_thread:
            mm = re.search(r"\bwhile\s*\(\s*(true|1)\s*\)", body)
            main_loop = mm.start() if mm else None
        for m in re.finditer(r"\bwhile\s*\(", body):
            if m.start() == main_loop:
                continue
            cond = body[m.end():match_brace(body, m.end() - 1, "(", ")") - 1]
            self.err(s, b0 + m.start(), "P4", "while (%s) loop %s: loops need a static bound" % (cond.strip(), where))
        for m in re.finditer(r"\bfor\s*\(", body):
            close = match_brace(body, m.end() - 1, "(", ")")
            head = body[m.end():close - 1]
            parts = split_top(head, ";")
            if len(parts) != 3:
                self.err(s, b0 + m.start(), "P4", "range-for or malformed for loop %s" % where)
                continue
            if not static_bound(parts[1]):
                self.err(s, b0 + m.start(), "P4", "for loop bound '%s' is not static %s" % (parts[1].strip(), where))
        for m in re.finditer(r"\b__int128\b", body):
            self.note(s, b0 + m.start(), "__int128 in %s: a 128-bit integer (sc_bigint<128> in an HLS flow)" % name)
        for m in re.finditer(r"\b(__builtin_\w+)\s*\(", body):
            self.note(s, b0 + m.start(), "%s in %s: a priority encoder in hardware" % (m.group(1), name))

    def run(self):
        if not self.modules:
            self.errors.append("%s: no hw/modules sources found" % self.hw_dir)
        self.check_files()
        self.check_icsc_files()
        self.check_member_arrays()
        self.check_register_arrays()
        self.check_process_code()
        return not self.errors


def check(hw_dir, quiet=False, icsc=False):
    c = Checker(hw_dir, icsc)
    ok = c.run()
    if not quiet:
        procs = c.processes()
        print("check_synth_subset: %d module files, %d datapath files, %d processes" %
              (len(c.modules), len(c.datapath), len(procs)))
        for n in c.notes:
            print(n)
        for e in c.icsc_findings:
            print(e.replace("] ", "] icsc: ", 1))
        for e in c.errors:
            print(e)
        if c.icsc_findings:
            print("check_synth_subset: %d ICSC findings reported, not failed (ICSC_PENDING, I7_PENDING, I14_PENDING, the per-unit registers' K > 2 forms: no design synthesises them)" % len(c.icsc_findings))
        print("check_synth_subset: %s" % ("PASS" if ok else "FAIL (%d violations)" % len(c.errors)))
    return ok, c.errors


# ---- self test: each kind of violation planted in a copy of hw/ must be caught -----------------
PLANTS = [
    ("P1", "modules/stage.hpp", "while (true) {", "while (true) {\n      double scale = 0.5; (void)scale;"),
    ("P1", "modules/fact_unit.hpp", "    o.mask = 0;", "    o.mask = 0;\n    const uint32_t w = uint32_t(2.5e1);"),
    ("P1", "modules/vertex_unit.hpp", "    o.eop = x.eop;", "    o.eop = x.eop;\n    float gain = 1; (void)gain;"),
    ("P2", "modules/index_unit.hpp", "    if (out) {", "    int* p = new int[4]; delete[] p;\n    if (out) {"),
    ("P2", "modules/splitter.hpp", "  void emit_children() {",
     "  void emit_children() {\n    std::vector<int> tmp; tmp.push_back(1);"),
    ("P4", "modules/tn_unit.hpp", "    o.mask = h.mask;",
     "    int spin = 0; while (spin < this->regs_.k_max) ++spin;\n    o.mask = h.mask;"),
    ("P4", "modules/fb_writer.hpp", "      bool pulse = false;",
     "      bool pulse = false;\n      for (uint32_t z = 0; z < c.passes; ++z) pulse = false;"),
    ("P4", "modules/decoder.hpp", "  void run() {", "  void run() {\n    for (int z = 0; z < depth_; ++z) {}"),
    ("F2", "modules/channels.hpp", "struct StageActivity {", "struct StageActivity {\n  virtual int hook() { return 0; }"),
    ("F2", "modules/channels.hpp", "struct SrcVertex {", "struct Tagged { int tag = 0; };\nstruct SrcVertex : virtual Tagged {"),
    ("F1", "modules/channels.hpp", "struct FrameCfg : CfgRegs, CfgFormat {",
     "struct FrameCfg : CfgRegs, CfgFormat {\n  sc_dt::sc_fixed<16, 8> gain;"),
    ("P1", "modules/index_unit.hpp", "    ix0_ = !i.eop && i.l >= regs_.l_near;\n",
     "    ix0_ = !i.eop && i.l >= regs_.l_near;\n    dp::VertexState s;\n    i.get_state(s);\n"
     "    x0_.set_index(dp::ray_index(s));\n"),
    ("C1", "modules/stage.hpp", "    reset_signal_is(rst, true);\n", ""),
    ("C1", "modules/decoder.hpp", "    reset_signal_is(rst, true);\n", ""),
    ("P5", "modules/splitter.hpp", "  void emit_children() {", "  void emit_children() {\n    if (!busy_) emit_children();"),
]


# ICSC rules: planted into a copy, caught when --icsc finds more of the rule than in the clean copy
ICSC_PLANTS = [
    ("I1", "modules/vertex_unit.hpp", "    o.first = x.first;", "    o.first = x.first;\n    x = from_skid ? hold_ : in_data.read();"),
    ("I2", "modules/vertex_unit.hpp", "    o.first = x.first;", "    o.first = x.first;\n    SrcVertex tmp = SrcVertex{};"),
    ("I3", "modules/vertex_unit.hpp", ("struct VertexUnit : Stage {", "    o.first = x.first;"),
     ("struct Spare {\n  dp::VertexIndex n;\n};\nstruct VertexUnit : Stage {", "    o.first = x.first;\n    Spare spare;")),
    ("I4", "modules/vertex_unit.hpp", "    o.first = x.first;", "    o.first = x.first;\n    int fb = dp::H.frac_bits;"),
    ("I5", "modules/vertex_unit.hpp", "    o.first = x.first;", "    o.first = x.first;\n    dp::stage1(regs_, &o.v[0], s);"),
    ("I6", "modules/vertex_unit.hpp", ("struct VertexUnit : Stage {", "  sc_core::sc_out<StageVertex> out_data;"),
     ("struct Spare {\n  dp::VertexIndex n;\n};\nstruct VertexUnit : Stage {",
      "  sc_core::sc_out<StageVertex> out_data;\n  sc_core::sc_out<Spare> spy;")),
    ("I11", "modules/vertex_unit.hpp", "    o.first = x.first;", "    o.first = x.first;\n    const int pz = dp::step_keep0(1u);\n"
     "    if (x.first) o.first = dp::step_leaves(pz + 1u) != 0;"),
    ("I7", "modules/vertex_unit.hpp", ("struct VertexUnit : Stage {", "  sc_core::sc_out<StageVertex> out_data;"),
     ("struct Spare {\n  int32_t w[2];\n};\nstruct VertexUnit : Stage {",
      "  sc_core::sc_out<StageVertex> out_data;\n  sc_core::sc_out<Spare> spy;\n  sc_core::sc_in<bool> pins[2];")),
    ("I7", "modules/vertex_unit.hpp", "  sc_core::sc_out<StageVertex> out_data;",
     "  sc_core::sc_out<StageVertex> out_data;\n  sc_core::sc_vector<sc_core::sc_in<bool>> taps;"),
    ("I8", "modules/channels.hpp", "    in = 0;\n    out = 0;\n", "    in = out = 0;\n"),
    ("I10", "modules/channels.hpp", "inline void lane_read(P& p, int q, T& x)", "inline void lane_read(P& p, int, T& x)"),
    ("I10", "datapath/datapath.hpp", "PTP_HOT int64_t abs64(int64_t x)", "PTP_HOT int64_t abs64(int64_t x, const int&)"),
    ("I8", "modules/fact_unit.hpp", "    culled_degenerate = 0;\n", "    culled_degenerate = off_screen = 0;\n"),
    ("I12", "modules/decoder.hpp", "    max_level = 0;\n", "    max_level = 0;\n    r_level = max_level + 1u;\n"),
    ("I13", "modules/decoder.hpp", "  int s0_ = 0, s1_ = 1, s2_ = 2;\n",
     "  int s0_ = 0, s1_ = 1, s2_ = 2;\n  uint64_t spare_[DEC_FIFO_BEATS][BEAT_WORDS];\n"),
    ("I14", "modules/vertex_unit.hpp", ("struct VertexUnit : Stage {", "    o.first = x.first;"),
     ("struct VertexUnit : Stage {\n  uint32_t spare_[4] = {};", "    o.first = x.first;\n    spare_[1] = 0;")),
]


def count_rule(errs, rule):
    return sum(1 for e in errs if "[%s]" % rule in e)


def planted_copy(hw_dir, d, rel, anchor, repl):
    """A copy of hw/ in d with the first `anchor` of rel replaced by `repl` (None: no anchor); anchor and
    repl may be tuples of as many anchors and replacements."""
    shutil.copytree(hw_dir, d)
    p = os.path.join(d, rel)
    with open(p, encoding="utf-8") as f:
        text = f.read()
    pairs = zip(anchor, repl) if isinstance(anchor, tuple) else [(anchor, repl)]
    for a, r in pairs:
        if a not in text:
            return None
        text = text.replace(a, r, 1)
    with open(p, "w", encoding="utf-8") as f:
        f.write(text)
    return d


def self_test(hw_dir):
    ok_all = True
    with tempfile.TemporaryDirectory() as tmp:
        base = os.path.join(tmp, "clean")
        shutil.copytree(hw_dir, base)
        ok, errs = check(base, quiet=True)
        print("clean copy of hw/: %s" % ("passes" if ok else "FAILS: " + "; ".join(errs)))
        ok_all &= ok
        for i, (rule, rel, anchor, repl) in enumerate(PLANTS):
            d = planted_copy(hw_dir, os.path.join(tmp, "plant%d" % i), rel, anchor, repl)
            if d is None:
                print("plant %d (%s in %s): anchor '%s' not found" % (i, rule, rel, anchor.strip()))
                ok_all = False
                continue
            ok, errs = check(d, quiet=True)
            caught = [e for e in errs if "[%s]" % rule in e]
            good = (not ok) and bool(caught)
            print("plant %d (%s in %s): %s" % (i, rule, rel, ("caught: " + caught[0]) if good else
                                              "NOT CAUGHT (" + "; ".join(errs) + ")"))
            ok_all &= good
        _, clean_icsc = check(base, quiet=True, icsc=True)
        for i, (rule, rel, anchor, repl) in enumerate(ICSC_PLANTS):
            d = planted_copy(hw_dir, os.path.join(tmp, "icsc%d" % i), rel, anchor, repl)
            if d is None:
                print("icsc plant %d (%s in %s): anchor '%s' not found" % (i, rule, rel, str(anchor).strip()))
                ok_all = False
                continue
            _, errs = check(d, quiet=True, icsc=True)
            good = count_rule(errs, rule) > count_rule(clean_icsc, rule)
            new = [e for e in errs if "[%s]" % rule in e and e not in clean_icsc]
            print("icsc plant %d (%s in %s): %s" % (i, rule, rel, ("caught: " + (new[0] if new else rule)) if good
                                                  else "NOT CAUGHT"))
            ok_all &= good
    print("self-test: %s" % ("PASS" if ok_all else "FAIL"))
    return ok_all


def main(argv):
    here = os.path.dirname(os.path.abspath(__file__))
    default_hw = os.path.join(os.path.dirname(here), "hw")
    if len(argv) > 1 and argv[1] == "--self-test":
        hw = argv[2] if len(argv) > 2 else default_hw
        return 0 if self_test(hw) else 1
    icsc = True  # the ICSC rules are failures (--icsc, the old opt-in, is still accepted)
    if len(argv) > 1 and argv[1] == "--icsc":
        argv = argv[:1] + argv[2:]
    hw = argv[1] if len(argv) > 1 else default_hw
    ok, _ = check(hw, icsc=icsc)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
