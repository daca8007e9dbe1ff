"""The process pool: workers kept between calls, shared-memory slots, chunks in flight.

It knows nothing of batches; :mod:`pinik.batch` runs its jobs on it.
"""
