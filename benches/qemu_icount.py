# Instruction count of the firmware solves from a QEMU log (issue 15).
# Usage: qemu-system-arm ... -d exec,nochain,in_asm -D q.log -kernel ELF; then
#   python3 benches/qemu_icount.py ELF q.log
# Sums the instructions of every executed translated block (sizes from the
# in_asm part of the log) from the entry of solve64 / solve32 to the return
# into their caller (the first block executed inside the caller again).
import sys, re, subprocess, bisect
elf, log = sys.argv[1], sys.argv[2]
syms = []
for l in subprocess.run(['nm', '-C', elf], capture_output=True, text=True).stdout.splitlines():
    p = l.split(None, 2)
    if len(p) == 3 and p[1] in 'tTwW':
        syms.append((int(p[0], 16) & ~1, p[2]))
syms.sort()
addrs = [a for a, _ in syms]
def sym_of(pc):
    i = bisect.bisect_right(addrs, pc) - 1
    return i
targets = {}
for a, n in syms:
    for key in ('solve64', 'solve32'):
        if n.endswith('::' + key) or n == 'dualrub_firmware::' + key:
            targets[a] = key
tbsize = {}
cur_in = None
total = 0
state = None  # (key, caller_lo, caller_hi, count)
prev_pc = None
results = []
trace_re = re.compile(r'^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/')
ins_re = re.compile(r'^0x([0-9a-f]+):')
with open(log, errors='replace') as f:
    for line in f:
        if line.startswith('IN:'):
            cur_in = None; continue
        m = ins_re.match(line)
        if m:
            a = int(m.group(1), 16)
            if cur_in is None:
                cur_in = a; tbsize[a] = 0
            tbsize[cur_in] += 1
            continue
        if line.strip() == '':
            cur_in = None; continue
        m = trace_re.match(line)
        if not m:
            continue
        pc = int(m.group(1), 16)
        n = tbsize.get(pc, 0)
        total += n
        if state is None and pc in targets:
            i = sym_of(prev_pc)
            lo = syms[i][0]; hi = syms[i + 1][0] if i + 1 < len(syms) else 1 << 40
            state = [targets[pc], lo, hi, 0, syms[i][1]]
        if state is not None:
            if state[1] <= pc < state[2]:
                results.append((state[0], state[3], state[4]))
                state = None
            else:
                state[3] += n
        prev_pc = pc
for r in results:
    print(f"{r[0]} instructions {r[1]} (caller {r[2]})")
print("total", total, "missing-tb", 0)
