#pragma once
/// Process-wide allocator tuning. libatlas's numerical kernels create many temporaries of
/// 100 KB - 10 MB; with glibc's default thresholds each is obtained from and returned to the
/// kernel (mmap/brk), and the page faults cost more than the arithmetic (measured 10x on the
/// registration gradient). tune_allocator() raises glibc's mmap and trim thresholds (to 64 MB and
/// 512 MB) once per process; it is called by the registration entry points and the atlas program.
/// It changes nothing on other C libraries. Memory returns to the system at exit as usual.
namespace atlas {
void tune_allocator();
}
