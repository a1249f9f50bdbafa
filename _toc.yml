# Reading order of the book (jupyter-book 1.x, jb-book format). Chapters are numbered in one
# sequence (a numbered part restarts its count, so all chapters sit in one part).
format: jb-book
root: book/intro
parts:
  - caption: Chapters
    numbered: true
    chapters:
      - file: notebooks/01_rig
      - file: notebooks/02_v4_shape
      - file: notebooks/03_dorsal_cip
      - file: notebooks/04_weight
      - file: notebooks/05_loc
      - file: notebooks/06_open_ended
      - file: notebooks/07_simulated_teacher
      - file: notebooks/08_cue_integration
      - file: notebooks/09_task_grasping
      - file: notebooks/10_capstone
  - caption: Summary
    chapters:
      - file: notebooks/results_at_a_glance
  - caption: Reference
    chapters:
      - file: book/notation
      - file: book/glossary
      - file: book/api/index
        sections:
          # one page per package of `recoglib_api_packages` (_config.yml), written at build time
          - glob: book/api/generated/*
  - caption: Back matter
    chapters:
      - file: book/bibliography
