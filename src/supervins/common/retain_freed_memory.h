#pragma once

namespace supervins {

/// Tells the C library's allocator to keep freed memory inside the process instead of returning
/// it to the kernel, so that memory freed at the end of one frame is reused, already mapped, by
/// the next.
///
/// Why: touching a fresh page costs ~13 us on the project's machines. glibc returns the free top
/// of its heaps to the kernel once it exceeds the trim threshold (by default twice the dynamic
/// mmap threshold, well under a megabyte) and serves blocks above the mmap threshold with fresh
/// mappings, so the per-frame temporaries of OpenCV (image pyramids, eigenvalue images, LK
/// buffers) came back as fresh pages every frame: ~590 page faults per mono KLT frame, ~60 % of
/// its CPU time (docs/benchmarks.md, "Memory").
///
/// The cost: the process keeps its peak heap size until it exits. Call it once, at the start of
/// a program, before other threads exist (mallopt is process-wide). Returns false when the C
/// library rejected a setting (then the defaults stay; nothing else changes).
bool retainFreedMemory();

/// Whether malloc is the C library's (false in an AddressSanitizer build: ASan replaces the
/// allocator, ignores mallopt and keeps freed blocks in its quarantine), i.e. whether
/// retainFreedMemory() can apply at all.
bool cLibraryAllocator();

}  // namespace supervins
