"""The report layer: figures (:mod:`.figures`, :mod:`.study_figures`), the main job
(:mod:`.main_job`), every command's JSON document (:mod:`.serialize`) and all-or-nothing
file output (:mod:`.files`). matplotlib is imported only inside the drawing functions."""
