/*
 * xstate-shim.c: lets Debian 12's User-Mode Linux (6.1um) run on x86-64
 * hosts whose XSAVE area is larger than UML's FPU buffer (CPUs with AMX).
 *
 * Why it exists: UML saves and restores every guest process's FPU/vector
 * state with ptrace(PTRACE_GETREGSET / PTRACE_SETREGSET, NT_X86_XSTATE)
 * through a fixed buffer sized at UML's build time (2696 bytes: AVX-512 and
 * PKRU, no AMX). The host kernel takes a SETREGSET of NT_X86_XSTATE only
 * with a buffer of at least its own XSAVE size and answers EFAULT otherwise
 * (a larger buffer is truncated, a smaller one is refused). With AMX that
 * size is 11008 bytes, so UML's first SETREGSET fails and it panics ("ptrace
 * set fp regs failed, errno = 14 ... Attempted to kill init"). UML 6.1 has no
 * option for this, so the fix sits between UML and glibc: this library,
 * loaded with LD_PRELOAD, overrides glibc's ptrace() for those two requests.
 *
 * What it does, only when the caller's buffer is smaller than the host's
 * XSAVE size (both from CPUID leaf 0xD):
 *   GETREGSET: read the whole state into a host-sized buffer, hand the
 *     caller its first iov_len bytes, and clear in that copy's XSTATE_BV the
 *     components that do not fit, so the copy claims nothing it lacks.
 *   SETREGSET: copy the caller's bytes into a host-sized buffer,
 *     clear in XSTATE_BV every component lying (partly) beyond the caller's
 *     buffer, and pass the full-size buffer. Those components are then put
 *     in their init state. That is exact for AMX: a UML guest process cannot
 *     enable AMX tiles (arch_prctl(ARCH_REQ_XCOMP_PERM) never reaches the
 *     host), so their state is always the init state anyway.
 * x87, SSE, AVX, AVX-512 and PKRU state all lie inside UML's 2696 bytes and
 * pass through in full. Every other request, and every request on a host
 * whose XSAVE area fits the caller's buffer (CPUs without AMX), goes
 * straight to glibc's ptrace() unchanged.
 *
 * Build: gcc -O2 -fPIC -shared -o xstate-shim.so xstate-shim.c -ldl
 * (scripts/socketcan-uml does this at run time).
 */
#define _GNU_SOURCE
#include <cpuid.h>
#include <dlfcn.h>
#include <elf.h>
#include <errno.h>
#include <stdarg.h>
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

/* Variadic like glibc's own, so calls through it follow the varargs ABI. */
typedef long (*ptrace_fn)(enum __ptrace_request, ...);
static ptrace_fn real_ptrace;

/* What CPUID leaf 0xD says about this host, read once at load time (CPUID
 * is slow in a virtual machine, which traps it, and UML makes two of these
 * requests per guest system call):
 *   host_size: the XSAVE size for the components enabled in XCR0
 *     (CPUID.(0xD,0).EBX), which is the size of the kernel's NT_X86_XSTATE
 *     regset; 0 when the CPU has no XSAVE or it exceeds BUF_SIZE (then
 *     nothing is changed);
 *   component_end[i]: where enabled component i ends in a standard-format
 *     XSAVE area (CPUID.(0xD,i).EBX + .EAX); components 0 (x87) and 1 (SSE)
 *     live in the legacy area and are left at 0. */
static size_t host_size;
static size_t component_end[64];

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
		component_end[i] = (size_t)offset + size;
	}
	host_size = b;
}

/* Clears in the XSAVE header's XSTATE_BV the components that do not lie
 * wholly in the first len bytes of the area. */
static void clear_beyond(unsigned char *area, size_t len)
{
	uint64_t bv;

	memcpy(&bv, area + XSAVE_HEADER_OFFSET, sizeof bv);
	for (unsigned int i = 2; i < 63; i++)
		if (component_end[i] > len)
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

static long xstate_regset(enum __ptrace_request req, pid_t pid, struct iovec *iov)
{
	size_t host = host_size;
	size_t len = iov->iov_len;
	unsigned char *area = take_area(host);
	struct iovec full = {.iov_len = host};
	long ret;
	int saved_errno;

	if (area == NULL) {
		errno = ENOMEM;
		return -1;
	}
	full.iov_base = area;
	if (req == PTRACE_SETREGSET) {
		/* The bytes past len need no zeroing: the kernel does not read
		 * the components cleared in XSTATE_BV, it initialises them. */
		memcpy(area, iov->iov_base, len);
		clear_beyond(area, len);
	}
	ret = real_ptrace(req, pid, (void *)(uintptr_t)NT_X86_XSTATE, &full);
	saved_errno = errno;
	if (ret == 0 && req == PTRACE_GETREGSET) {
		/* As the kernel would report a buffer it had to truncate. */
		size_t got = full.iov_len < len ? full.iov_len : len;

		memcpy(iov->iov_base, area, got);
		if (got >= XSAVE_HEADER_END)
			clear_beyond(iov->iov_base, got);
		iov->iov_len = got;
	}
	give_area(area, host);
	errno = saved_errno;
	return ret;
}

/* glibc's prototype: ptrace(request, pid, addr, data), variadic. */
long ptrace(enum __ptrace_request req, ...)
{
	va_list ap;
	pid_t pid;
	void *addr, *data;

	va_start(ap, req);
	pid = va_arg(ap, pid_t);
	addr = va_arg(ap, void *);
	data = va_arg(ap, void *);
	va_end(ap);

	if (real_ptrace == NULL)
		real_ptrace = (ptrace_fn)dlsym(RTLD_NEXT, "ptrace");
	if ((req == PTRACE_GETREGSET || req == PTRACE_SETREGSET) &&
	    (uintptr_t)addr == NT_X86_XSTATE && data != NULL) {
		struct iovec *iov = data;

		/* Only a buffer that holds the legacy area and the XSAVE header
		 * but is smaller than the host's needs help. */
		if (host_size != 0 && iov->iov_len >= XSAVE_HEADER_END && iov->iov_len < host_size)
			return xstate_regset(req, pid, iov);
	}
	return real_ptrace(req, pid, addr, data);
}
