/*
 * xstate-shim.c: lets Debian 12's User-Mode Linux (6.1um) run on x86-64
 * hosts whose XSAVE area is larger than UML's FPU buffer (CPUs with AMX).
 *
 * Why it exists: UML saves and restores every guest process's FPU/vector
 * state with ptrace(PTRACE_GETREGSET / PTRACE_SETREGSET, NT_X86_XSTATE)
 * through a fixed buffer sized at UML's build time (2696 bytes: AVX-512 and
 * PKRU in Intel's layout, no AMX). The host kernel's rules for that regset
 * (kernel/ptrace.c ptrace_regset(), arch/x86/kernel/fpu/regset.c), where K
 * is the host's XSAVE size (CPUID.(0xD,0).EBX for the features in XCR0):
 *   - iov_len not a multiple of 8: EINVAL;
 *   - iov_len is first cut to K (a longer buffer is fine);
 *   - GETREGSET writes the first iov_len bytes of the state and sets
 *     iov_len to what it wrote: min(iov_len, K);
 *   - SETREGSET needs exactly K bytes after the cut (xstateregs_set: "a
 *     whole standard-format XSAVE buffer is needed"), EFAULT otherwise; so
 *     a buffer of K bytes or more works and a shorter one is refused.
 * With AMX, K is 11008, so UML's first SETREGSET fails and it panics
 * ("ptrace set fp regs failed, errno = 14 ... Attempted to kill init").
 * Where K <= 2696 (no AMX: Intel with AVX-512 gives 2696, AMD's AVX-512
 * layout 2432, AVX only 832) the kernel's own rules already do the right
 * thing: UML reads K bytes and writes K bytes, and the shim stays out.
 * UML 6.1 has no option for this, so the fix sits between UML and glibc:
 * this library, loaded with LD_PRELOAD, overrides glibc's ptrace() for
 * those two requests.
 *
 * What it does, only when the caller's buffer is shorter than K:
 *   GETREGSET: read the whole state into a K-byte buffer, hand the caller
 *     its first iov_len bytes, and clear in that copy's XSTATE_BV the
 *     components that do not fit, so the copy claims nothing it lacks.
 *   SETREGSET: copy the caller's bytes into a K-byte buffer, clear in
 *     XSTATE_BV every component lying (partly) beyond the caller's buffer,
 *     and pass the full-size buffer. Those components are then put in their
 *     init state. That is exact for AMX: a UML guest process cannot enable
 *     AMX tiles (arch_prctl(ARCH_REQ_XCOMP_PERM) never reaches the host),
 *     so their state is always the init state anyway.
 * Every other request, and every request with a buffer of K bytes or more,
 * goes straight to glibc's ptrace() unchanged.
 *
 * The decision and the buffer arithmetic (xstate_shim_regset) take the
 * host's sizes and the kernel's call as arguments, so that a test can drive
 * them with simulated hosts (tests/socketcan/test_xstate_shim_model.py
 * builds this file with -DXSTATE_SHIM_MODEL, which leaves out the CPUID
 * reading and the ptrace() override).
 *
 * Build: gcc -O2 -fPIC -shared -o xstate-shim.so xstate-shim.c -ldl
 * (scripts/socketcan-uml does this at run time).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <elf.h>
#include <errno.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/ptrace.h>
#include <sys/types.h>
#include <sys/uio.h>

#ifndef NT_X86_XSTATE
#define NT_X86_XSTATE 0x202
#endif

/* The XSAVE header (XSTATE_BV, XCOMP_BV, reserved) follows the 512-byte
 * legacy (FXSAVE) area: Intel SDM vol. 1, 13.4. */
#define XSAVE_HEADER_OFFSET 512
#define XSAVE_HEADER_END (XSAVE_HEADER_OFFSET + 64)

/* A static buffer rather than the stack: UML calls ptrace() on its own small
 * kernel stacks. 64 KiB is far above any XSAVE size so far (11008 with AMX);
 * a larger host is left alone (see read_cpuid()). */
#define BUF_SIZE 65536
static unsigned char buffer[BUF_SIZE] __attribute__((aligned(64)));
static volatile int buffer_busy; /* guards buffer against a re-entrant call */

/* What the shim knows of the host:
 *   size: the kernel's NT_X86_XSTATE size K; 0 when the CPU has no XSAVE or
 *     K exceeds BUF_SIZE (then nothing is changed);
 *   component_end[i]: where enabled component i ends in the standard-format
 *     area (CPUID.(0xD,i).EBX + .EAX, the host's own offsets: AMD's differ
 *     from Intel's); components 0 (x87) and 1 (SSE) live in the legacy area
 *     and stay 0, as do components the OS has not enabled. */
struct xstate_host {
	size_t size;
	size_t component_end[64];
};

/* The kernel's regset call: 0, or a negative errno (as the raw system call
 * returns it). iov->iov_len is updated as the kernel updates it. */
typedef long (*xstate_kernel_fn)(int req, pid_t pid, struct iovec *iov);

/* Clears in the XSAVE header's XSTATE_BV the components that do not lie
 * wholly in the first len bytes of the area. */
static void clear_beyond(const struct xstate_host *host, unsigned char *area, size_t len)
{
	uint64_t bv;

	memcpy(&bv, area + XSAVE_HEADER_OFFSET, sizeof bv);
	for (unsigned int i = 2; i < 63; i++)
		if (host->component_end[i] > len)
			bv &= ~(1ULL << i);
	memcpy(area + XSAVE_HEADER_OFFSET, &bv, sizeof bv);
}

/* A host-sized scratch area: the static buffer, or (if a signal handler
 * re-enters ptrace() while it is in use) a fresh mapping. */
static unsigned char *take_area(size_t size)
{
	void *p;

	if (!__atomic_exchange_n(&buffer_busy, 1, __ATOMIC_ACQUIRE))
		return buffer;
	p = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
	return p == MAP_FAILED ? NULL : p;
}

static void give_area(unsigned char *area, size_t size)
{
	if (area == buffer)
		__atomic_store_n(&buffer_busy, 0, __ATOMIC_RELEASE);
	else
		munmap(area, size);
}

/* Whether the shim steps in: only for a buffer that holds the legacy area and
 * the XSAVE header but is shorter than the host's area. A buffer of the
 * host's size or longer is one the kernel takes as it is; a length that is
 * not a multiple of 8 is left to the kernel to refuse (EINVAL), as it would
 * without the shim. */
static int needs_shim(const struct xstate_host *host, size_t len)
{
	return host->size != 0 && host->size <= BUF_SIZE && len >= XSAVE_HEADER_END &&
	       len % 8 == 0 && len < host->size;
}

static long shimmed_regset(const struct xstate_host *host, int req, pid_t pid,
			   struct iovec *iov, xstate_kernel_fn kernel)
{
	size_t size = host->size;
	size_t len = iov->iov_len;
	unsigned char *area = take_area(size);
	struct iovec full = {.iov_len = size};
	long ret;

	if (area == NULL)
		return -ENOMEM;
	full.iov_base = area;
	if (req == PTRACE_SETREGSET) {
		/* The bytes past len need no zeroing: the kernel does not read
		 * the components cleared in XSTATE_BV, it initialises them. */
		memcpy(area, iov->iov_base, len);
		clear_beyond(host, area, len);
	}
	ret = kernel(req, pid, &full);
	if (ret == 0 && req == PTRACE_GETREGSET) {
		/* As the kernel reports a buffer it had to cut. */
		size_t got = full.iov_len < len ? full.iov_len : len;

		memcpy(iov->iov_base, area, got);
		if (got >= XSAVE_HEADER_END)
			clear_beyond(host, iov->iov_base, got);
		iov->iov_len = got;
	}
	give_area(area, size);
	return ret;
}

/* The shim's whole logic for one NT_X86_XSTATE GETREGSET or SETREGSET. */
long xstate_shim_regset(const struct xstate_host *host, int req, pid_t pid,
			struct iovec *iov, xstate_kernel_fn kernel)
{
	if ((req == PTRACE_GETREGSET || req == PTRACE_SETREGSET) && needs_shim(host, iov->iov_len))
		return shimmed_regset(host, req, pid, iov, kernel);
	return kernel(req, pid, iov);
}

#ifndef XSTATE_SHIM_MODEL
#include <cpuid.h>

/* Variadic like glibc's own, so calls through it follow the varargs ABI. */
typedef long (*ptrace_fn)(enum __ptrace_request, ...);
static ptrace_fn real_ptrace;

/* Read once at load time: CPUID is slow in a virtual machine, which traps
 * it, and UML makes two of these requests per guest system call. */
static struct xstate_host this_host;

__attribute__((constructor)) static void read_cpuid(void)
{
	unsigned int a, b, c, d;
	uint32_t lo, hi;
	uint64_t xcr0;

	if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & bit_OSXSAVE))
		return;
	if (__get_cpuid_max(0, NULL) < 0xD)
		return;
	__cpuid_count(0xD, 0, a, b, c, d);
	if (b > BUF_SIZE)
		return;
	/* XCR0: the user state components the OS has enabled. */
	__asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
	xcr0 = ((uint64_t)hi << 32) | lo;
	for (unsigned int i = 2; i < 63; i++) {
		unsigned int size, offset;

		if (!(xcr0 & (1ULL << i)))
			continue;
		__cpuid_count(0xD, i, size, offset, c, d);
		this_host.component_end[i] = (size_t)offset + size;
	}
	this_host.size = b;
}

static long kernel_regset(int req, pid_t pid, struct iovec *iov)
{
	long ret = real_ptrace((enum __ptrace_request)req, pid,
			       (void *)(uintptr_t)NT_X86_XSTATE, iov);

	return ret < 0 ? -errno : ret;
}

/* glibc's prototype: ptrace(request, pid, addr, data), variadic. */
long ptrace(enum __ptrace_request req, ...)
{
	va_list ap;
	pid_t pid;
	void *addr, *data;
	long ret;

	va_start(ap, req);
	pid = va_arg(ap, pid_t);
	addr = va_arg(ap, void *);
	data = va_arg(ap, void *);
	va_end(ap);

	if (real_ptrace == NULL)
		real_ptrace = (ptrace_fn)dlsym(RTLD_NEXT, "ptrace");
	if ((req != PTRACE_GETREGSET && req != PTRACE_SETREGSET) ||
	    (uintptr_t)addr != NT_X86_XSTATE || data == NULL)
		return real_ptrace(req, pid, addr, data);
	ret = xstate_shim_regset(&this_host, req, pid, data, kernel_regset);
	if (ret < 0) {
		errno = (int)-ret;
		return -1;
	}
	return ret;
}

#endif /* XSTATE_SHIM_MODEL */
