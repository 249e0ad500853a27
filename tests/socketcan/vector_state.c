/*
 * vector_state.c: do the vector registers of a process survive context
 * switches? tests/socketcan/test_guest_vector_state.py compiles and runs it
 * inside the User-Mode Linux guest, where every switch goes through UML's
 * ptrace(GETREGSET/SETREGSET, NT_X86_XSTATE) save and restore (and, on AMX
 * hosts, through scripts/uml/xstate-shim.c). A wrong save/restore shows as
 * lost SSE/AVX/AVX-512 state, which nothing else in the suite would notice
 * reliably.
 *
 * Usage: vector_state PROCESSES THREADS ROUNDS YIELDS [sse|avx|avx512]
 * PROCESSES processes x THREADS threads each, all at once. In every round a
 * thread loads distinct values (per process, thread, round and register)
 * into the widest registers the CPU and OS support: zmm0-31 and the opmask
 * registers k0-7 with AVX-512, else ymm0-15 with AVX, else xmm0-15. Then it
 * makes YIELDS sched_yield system calls, reads every register back and
 * compares. Load, yields and read-back are one asm block, so no compiler
 * code can touch the registers in between. A narrower mode can be asked for
 * (to exercise that path on a wider CPU).
 *
 * Prints "mode=... context_switches=S checked_registers=N
 * mismatched_registers=M"; exits 0 when
 * every value came back, 1 when any did not, 2 on bad usage or errors.
 * Built with -DVECTOR_STATE_CORRUPT it destroys part of the state itself
 * after the yields (the upper halves with vzeroupper, or xmm15), to show
 * that a loss is detected.
 */
#define _GNU_SOURCE
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

enum mode { SSE, AVX, AVX512 };

static const char *const mode_names[] = {"sse", "avx", "avx512"};
static const char *const reg_names[] = {"xmm", "ymm", "zmm"};
static const int vector_regs[] = {16, 16, 32};
static const int vector_bytes[] = {16, 32, 64};

#ifdef VECTOR_STATE_CORRUPT
#define CORRUPT_WIDE "vzeroupper\n\t"
#define CORRUPT_SSE "pxor %%xmm15, %%xmm15\n\t"
#else
#define CORRUPT_WIDE ""
#define CORRUPT_SSE ""
#endif

/* YIELDS sched_yield system calls, made directly (rax, rcx and r11 are the
 * only registers a syscall changes). */
#define YIELD_LOOP                                  \
	"1:\n\t"                                    \
	"mov $" SYSNO(SYS_sched_yield) ", %%eax\n\t" \
	"syscall\n\t"                               \
	"dec %[left]\n\t"                           \
	"jnz 1b\n\t"
#define SYSNO_(n) #n
#define SYSNO(n) SYSNO_(n)

#define R16(m)                                                                         \
	m(0) m(1) m(2) m(3) m(4) m(5) m(6) m(7) m(8) m(9) m(10) m(11) m(12) m(13) m(14) \
	    m(15)
#define R32(m)                                                                          \
	R16(m) m(16) m(17) m(18) m(19) m(20) m(21) m(22) m(23) m(24) m(25) m(26) m(27) \
	    m(28) m(29) m(30) m(31)

#define LD_X(n) "movdqu " #n "*16(%[in]), %%xmm" #n "\n\t"
#define ST_X(n) "movdqu %%xmm" #n ", " #n "*16(%[out])\n\t"
#define LD_Y(n) "vmovdqu " #n "*32(%[in]), %%ymm" #n "\n\t"
#define ST_Y(n) "vmovdqu %%ymm" #n ", " #n "*32(%[out])\n\t"
#define LD_Z(n) "vmovdqu64 " #n "*64(%[in]), %%zmm" #n "\n\t"
#define ST_Z(n) "vmovdqu64 %%zmm" #n ", " #n "*64(%[out])\n\t"
/* Opmask registers after the 2048 bytes of zmm0-31, 8 bytes each. kmovq
 * needs AVX512BW; with AVX512F alone kmovw moves their low 16 bits. */
#define LD_KQ(n) "kmovq 2048+" #n "*8(%[in]), %%k" #n "\n\t"
#define ST_KQ(n) "kmovq %%k" #n ", 2048+" #n "*8(%[out])\n\t"
#define LD_KW(n) "kmovw 2048+" #n "*8(%[in]), %%k" #n "\n\t"
#define ST_KW(n) "kmovw %%k" #n ", 2048+" #n "*8(%[out])\n\t"
#define K8(m) m(0) m(1) m(2) m(3) m(4) m(5) m(6) m(7)

#define CLOBBER_X16 \
	"xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "xmm9", \
	    "xmm10", "xmm11", "xmm12", "xmm13", "xmm14", "xmm15"
#define CLOBBER_X32                                                                    \
	CLOBBER_X16, "xmm16", "xmm17", "xmm18", "xmm19", "xmm20", "xmm21", "xmm22", "xmm23", \
	    "xmm24", "xmm25", "xmm26", "xmm27", "xmm28", "xmm29", "xmm30", "xmm31"
#define CLOBBER_K "k0", "k1", "k2", "k3", "k4", "k5", "k6", "k7"

#define AREA_BYTES (32 * 64 + 8 * 8)

static void run_sse(const void *in, void *out, long yields)
{
	__asm__ volatile(R16(LD_X) YIELD_LOOP CORRUPT_SSE R16(ST_X)
			 : [left] "+r"(yields)
			 : [in] "r"(in), [out] "r"(out)
			 : "rax", "rcx", "r11", "memory", "cc", CLOBBER_X16);
}

static void run_avx(const void *in, void *out, long yields)
{
	__asm__ volatile(R16(LD_Y) YIELD_LOOP CORRUPT_WIDE R16(ST_Y) "vzeroupper\n\t"
			 : [left] "+r"(yields)
			 : [in] "r"(in), [out] "r"(out)
			 : "rax", "rcx", "r11", "memory", "cc", CLOBBER_X16);
}

/* The target attribute lets the clobber list name xmm16-31 and k0-7. */
__attribute__((target("avx512f"))) static void run_avx512(const void *in, void *out,
							   long yields, int kq)
{
	if (kq)
		__asm__ volatile(R32(LD_Z) K8(LD_KQ) YIELD_LOOP CORRUPT_WIDE R32(ST_Z)
				     K8(ST_KQ) "vzeroupper\n\t"
				 : [left] "+r"(yields)
				 : [in] "r"(in), [out] "r"(out)
				 : "rax", "rcx", "r11", "memory", "cc", CLOBBER_X32, CLOBBER_K);
	else
		__asm__ volatile(R32(LD_Z) K8(LD_KW) YIELD_LOOP CORRUPT_WIDE R32(ST_Z)
				     K8(ST_KW) "vzeroupper\n\t"
				 : [left] "+r"(yields)
				 : [in] "r"(in), [out] "r"(out)
				 : "rax", "rcx", "r11", "memory", "cc", CLOBBER_X32, CLOBBER_K);
}

/* Totals over all processes, in memory shared across fork(). */
struct totals {
	long checked, mismatched, switches;
	int reported; /* mismatches printed so far (a few are enough) */
};

static enum mode mode;
static int kq; /* 64-bit opmask moves (AVX512BW) */
static long rounds, yields;
static struct totals *totals;

struct job {
	int process, thread;
};

/* splitmix64: a cheap, well-mixed sequence, so every register of every
 * thread and round holds a different value. */
static uint64_t mix(uint64_t *s)
{
	uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
	return z ^ (z >> 31);
}

static void *worker(void *arg)
{
	const struct job *job = arg;
	const int nv = vector_regs[mode], width = vector_bytes[mode];
	unsigned char in[AREA_BYTES] __attribute__((aligned(64)));
	unsigned char out[AREA_BYTES] __attribute__((aligned(64)));
	long checked = 0, mismatched = 0;

	for (long r = 0; r < rounds; r++) {
		uint64_t seed = (uint64_t)job->process << 56 | (uint64_t)job->thread << 48 | (uint64_t)r;

		for (size_t i = 0; i < AREA_BYTES / 8; i++) {
			uint64_t v = mix(&seed);

			memcpy(in + 8 * i, &v, 8);
		}
		memset(out, 0, sizeof out);
		if (mode == AVX512)
			run_avx512(in, out, yields, kq);
		else if (mode == AVX)
			run_avx(in, out, yields);
		else
			run_sse(in, out, yields);

		for (int n = 0; n < nv + (mode == AVX512 ? 8 : 0); n++) {
			int is_k = n >= nv;
			size_t at = is_k ? 2048 + 8 * (size_t)(n - nv) : (size_t)n * width;
			size_t len = is_k ? (kq ? 8 : 2) : (size_t)width;

			checked++;
			if (memcmp(in + at, out + at, len) == 0)
				continue;
			mismatched++;
			if (__atomic_fetch_add(&totals->reported, 1, __ATOMIC_RELAXED) < 5)
				fprintf(stderr, "mismatch: process %d thread %d round %ld %s%d\n",
					job->process, job->thread, r,
					is_k ? "k" : reg_names[mode],
					is_k ? n - nv : n);
		}
	}
	/* How often this thread was switched out: the test's premise. */
	struct rusage ru;

	if (getrusage(RUSAGE_THREAD, &ru) == 0)
		__atomic_fetch_add(&totals->switches, ru.ru_nvcsw + ru.ru_nivcsw, __ATOMIC_RELAXED);
	__atomic_fetch_add(&totals->checked, checked, __ATOMIC_RELAXED);
	__atomic_fetch_add(&totals->mismatched, mismatched, __ATOMIC_RELAXED);
	return NULL;
}

static int run_process(int process, int threads)
{
	pthread_t tid[threads];
	struct job jobs[threads];

	for (int t = 0; t < threads; t++) {
		jobs[t] = (struct job){process, t};
		if (pthread_create(&tid[t], NULL, worker, &jobs[t]) != 0) {
			perror("pthread_create");
			return 2;
		}
	}
	for (int t = 0; t < threads; t++)
		pthread_join(tid[t], NULL);
	return 0;
}

static long arg(const char *s, const char *name)
{
	char *end;
	long v = strtol(s, &end, 10);

	if (*s == '\0' || *end != '\0' || v < 1 || v > 1000000) {
		fprintf(stderr, "vector_state: %s must be an integer in [1, 1000000], not '%s'\n",
			name, s);
		exit(2);
	}
	return v;
}

int main(int argc, char **argv)
{
	long processes, threads;
	int status = 0;

	if (argc != 5 && argc != 6) {
		fprintf(stderr, "usage: vector_state PROCESSES THREADS ROUNDS YIELDS [sse|avx|avx512]\n");
		return 2;
	}
	processes = arg(argv[1], "PROCESSES");
	threads = arg(argv[2], "THREADS");
	rounds = arg(argv[3], "ROUNDS");
	yields = arg(argv[4], "YIELDS");

	/* libgcc's checks include the OS side (XCR0), not just CPUID. */
	__builtin_cpu_init();
	mode = __builtin_cpu_supports("avx512f") ? AVX512
	       : __builtin_cpu_supports("avx")	 ? AVX
						 : SSE;
	if (argc == 6) {
		int asked = -1;

		for (int m = SSE; m <= AVX512; m++)
			if (strcmp(argv[5], mode_names[m]) == 0)
				asked = m;
		if (asked < 0 || asked > (int)mode) {
			fprintf(stderr, "vector_state: mode must be one of sse..%s here, not '%s'\n",
				mode_names[mode], argv[5]);
			return 2;
		}
		mode = (enum mode)asked;
	}
	kq = mode == AVX512 && __builtin_cpu_supports("avx512bw");

	totals = mmap(NULL, sizeof *totals, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS,
		      -1, 0);
	if (totals == MAP_FAILED) {
		perror("mmap");
		return 2;
	}
	for (long p = 0; p < processes; p++) {
		pid_t pid = fork();

		if (pid < 0) {
			perror("fork");
			return 2;
		}
		if (pid == 0)
			_exit(run_process((int)p, (int)threads));
	}
	for (long p = 0; p < processes; p++) {
		int ws;

		if (wait(&ws) < 0 || !WIFEXITED(ws) || WEXITSTATUS(ws) != 0)
			status = 2;
	}
	printf("mode=%s opmask_bits=%d processes=%ld threads=%ld rounds=%ld yields=%ld "
	       "context_switches=%ld checked_registers=%ld mismatched_registers=%ld\n",
	       mode_names[mode], mode == AVX512 ? (kq ? 64 : 16) : 0, processes, threads, rounds,
	       yields, totals->switches, totals->checked, totals->mismatched);
	if (status)
		return status;
	return totals->mismatched ? 1 : 0;
}
