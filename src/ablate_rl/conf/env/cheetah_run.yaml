name: cheetah_run
