/*
 * xstate_probe.c: checks scripts/uml/xstate-shim.c against the host kernel
 * (tests/socketcan/test_xstate_shim.py runs it with the shim preloaded).
 *
 * It stops a child with AVX-512 and AMX state in use (where the CPU has
 * them) and
 * reads and writes that child's NT_X86_XSTATE regset twice over: through
 * ptrace(), which the shim overrides, and through the raw system call,
 * which it cannot see. Comparing the two shows what the shim changes:
 *   full_*   a buffer of the kernel's own size: must be untouched;
 *   small_*  UML's 2696-byte buffer: the raw SETREGSET is refused where the
 *            host's XSAVE area is larger (the bug), the shimmed one must
 *            write exactly the bytes given (the first min(2696, K) of them,
 *            K the kernel's size: a longer buffer is cut to K), and the
 *            shimmed GETREGSET must return exactly the kernel's first
 *            min(2696, K) bytes but for XSTATE_BV, writing nothing past them.
 *   cpuid_*  what CPUID leaf 0xD says (the shim's own source of K and of
 *            where each component ends), and beyond_bv: the enabled
 *            components that end past 2696, which a 2696-byte copy lacks.
 * Prints key=value pairs; exits 0 when it could run the checks, 2 if not.
 */
#define _GNU_SOURCE
#include <cpuid.h>
#include <elf.h>
#include <errno.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ptrace.h>
#include <sys/syscall.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#ifndef NT_X86_XSTATE
#define NT_X86_XSTATE 0x202
#endif
#define UML_LEN 2696 /* UML 6.1's buffer */
#define BV_OFFSET 512
#define BIG 65536

static unsigned char raw_state[BIG], shim_state[BIG], scratch[BIG];

static long regset(int shimmed, int req, pid_t pid, void *buf, size_t *len)
{
	struct iovec iov = {buf, *len};
	long ret = shimmed ? ptrace(req, pid, (void *)NT_X86_XSTATE, &iov)
			   : syscall(SYS_ptrace, req, pid, (void *)NT_X86_XSTATE, &iov);
	*len = iov.iov_len;
	return ret < 0 ? -errno : 0;
}

static uint64_t bv(const unsigned char *area)
{
	uint64_t v;

	memcpy(&v, area + BV_OFFSET, sizeof v);
	return v;
}

/* Equal, apart from the 8 bytes of XSTATE_BV. */
static int same_but_bv(const unsigned char *a, const unsigned char *b, size_t len)
{
	return memcmp(a, b, BV_OFFSET) == 0 &&
	       memcmp(a + BV_OFFSET + 8, b + BV_OFFSET + 8, len - BV_OFFSET - 8) == 0;
}

__attribute__((target("avx512f"))) static void use_avx512(void)
{
	static const uint64_t pattern[8] = {1, 2, 3, 4, 5, 6, 7, 0x0123456789abcdefULL};

	__asm__ volatile("vmovdqu64 %0, %%zmm31\n\tkmovw %1, %%k7"
			 :
			 : "m"(pattern), "r"(0x5a5a)
			 : "xmm31", "k7");
}

/* AMX tiles in use (state components 17 and 18, past UML's buffer), once
 * the kernel has granted the permission. */
static int use_amx(void)
{
	struct {
		uint8_t palette, start_row, reserved[14];
		uint16_t colsb[16];
		uint8_t rows[16];
	} cfg = {.palette = 1};
	static uint8_t tile[16 * 64];
	unsigned int a, b, c, d;

	if (!__get_cpuid_count(7, 0, &a, &b, &c, &d) || !(d & (1u << 24))) /* AMX-TILE */
		return 0;
	if (syscall(SYS_arch_prctl, 0x1023 /* ARCH_REQ_XCOMP_PERM */, 18 /* XTILEDATA */) != 0)
		return 0;
	for (size_t i = 0; i < sizeof tile; i++)
		tile[i] = (uint8_t)(i + 1);
	cfg.colsb[0] = 64;
	cfg.rows[0] = 16;
	__asm__ volatile("ldtilecfg %0\n\ttileloadd (%1,%2,1), %%tmm0"
			 :
			 : "m"(cfg), "r"(tile), "r"(64L)
			 : "memory");
	return 1;
}

/* CPUID leaf 0xD: the XSAVE size for XCR0's components, and the mask of
 * enabled components ending past UML's buffer. */
static void read_cpuid(unsigned int *cpuid_size, uint64_t *beyond_bv, uint64_t *xcr0)
{
	unsigned int a, b, c, d;
	uint32_t lo, hi;

	__cpuid_count(0xD, 0, a, b, c, d);
	*cpuid_size = b;
	__asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
	*xcr0 = ((uint64_t)hi << 32) | lo;
	*beyond_bv = 0;
	for (unsigned int i = 2; i < 63; i++) {
		if (!(*xcr0 & (1ULL << i)))
			continue;
		__cpuid_count(0xD, i, a, b, c, d);
		if ((size_t)a + b > UML_LEN)
			*beyond_bv |= 1ULL << i;
	}
}

/* Whether bytes [from, to] of area still hold the fill byte. */
static int untouched(const unsigned char *area, size_t from, size_t to)
{
	for (size_t i = from; i <= to; i++)
		if (area[i] != 0xee)
			return 0;
	return 1;
}

int main(void)
{
	pid_t pid;
	int ws;
	size_t size, len, cmp_len;
	long ret;
	unsigned int cpuid_size;
	uint64_t beyond_bv, xcr0;

	__builtin_cpu_init();
	pid = fork();
	if (pid == 0) {
		ptrace(PTRACE_TRACEME, 0, NULL, NULL);
		if (__builtin_cpu_supports("avx512f"))
			use_avx512();
		use_amx();
		raise(SIGSTOP);
		_exit(0);
	}
	if (pid < 0 || waitpid(pid, &ws, 0) != pid || !WIFSTOPPED(ws)) {
		fprintf(stderr, "xstate_probe: could not stop a traced child\n");
		return 2;
	}

	/* The kernel's size: it shortens a larger buffer to its own. */
	size = BIG;
	if ((ret = regset(0, PTRACE_GETREGSET, pid, raw_state, &size)) != 0) {
		fprintf(stderr, "xstate_probe: no NT_X86_XSTATE regset here (%s)\n", strerror(-ret));
		kill(pid, SIGKILL);
		return 2;
	}
	printf("kernel_size=%zu raw_bv=%#llx\n", size, (unsigned long long)bv(raw_state));
	read_cpuid(&cpuid_size, &beyond_bv, &xcr0);
	printf("cpuid_size=%u cpuid_xcr0=%#llx beyond_bv=%#llx\n", cpuid_size,
	       (unsigned long long)xcr0, (unsigned long long)beyond_bv);
	cmp_len = size < UML_LEN ? size : UML_LEN;

	/* A full-size buffer: the shim must pass it through. */
	len = BIG;
	ret = regset(1, PTRACE_GETREGSET, pid, shim_state, &len);
	printf("full_get=%ld full_get_len=%zu full_get_same=%d\n", ret, len,
	       ret == 0 && len == size && memcmp(shim_state, raw_state, size) == 0);
	len = size;
	ret = regset(1, PTRACE_SETREGSET, pid, raw_state, &len);
	len = BIG;
	regset(0, PTRACE_GETREGSET, pid, scratch, &len);
	printf("full_set=%ld full_set_same=%d\n", ret, memcmp(scratch, raw_state, size) == 0);

	/* UML's buffer. */
	len = UML_LEN;
	ret = regset(0, PTRACE_SETREGSET, pid, raw_state, &len);
	printf("small_raw_set=%ld\n", ret);

	len = UML_LEN;
	memset(shim_state, 0xee, sizeof shim_state);
	ret = regset(1, PTRACE_GETREGSET, pid, shim_state, &len);
	printf("small_get=%ld small_get_len=%zu small_get_same=%d small_get_bv=%#llx "
	       "small_get_untouched_after=%d\n",
	       ret, len, ret == 0 && same_but_bv(shim_state, raw_state, cmp_len),
	       (unsigned long long)bv(shim_state), untouched(shim_state, len, UML_LEN));

	/* Write a new xmm0 (bytes 160..175) through UML's buffer; everything
	 * else in the first min(2696, K) bytes must come back as it was. */
	memcpy(scratch, raw_state, UML_LEN);
	for (int i = 0; i < 16; i++)
		scratch[160 + i] = (unsigned char)(0xa0 + i);
	scratch[BV_OFFSET] |= 2; /* SSE state present, so xmm0 is taken */
	len = UML_LEN;
	ret = regset(1, PTRACE_SETREGSET, pid, scratch, &len);
	len = BIG;
	regset(0, PTRACE_GETREGSET, pid, shim_state, &len);
	printf("small_set=%ld small_set_written=%d small_set_bv=%#llx\n", ret,
	       ret == 0 && same_but_bv(shim_state, scratch, cmp_len),
	       (unsigned long long)bv(shim_state));

	kill(pid, SIGKILL);
	waitpid(pid, &ws, 0);
	return 0;
}
