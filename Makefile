# The two set-up commands of the README: `make demo` (main job) and `make test`.
.PHONY: demo test venv package gallery clean

demo:
	tools/venv.sh 313
	.venv/bin/python tools/demo.py

test:
	tools/test.sh

# The README's pictures (docs/img): bunny animation (GIF, MP4, strip), Fig. 8 methods and plot,
# profile presets; Cycles CPU with the bpy module. Not part of `make test` (a test runs --tiny).
gallery:
	tools/venv.sh 313
	.venv/bin/python tools/gallery.py

venv:
	tools/venv.sh 313
	tools/venv.sh 311

# Per-platform extension zips in dist/ (Blender's blender_ext.py build + validate, from the
# bpy wheel); wheels are downloaded into the git-ignored wheels/ (WHEELS=dir to cache elsewhere).
WHEELS ?= wheels
package:
	tools/venv.sh 313
	.venv/bin/python tools/package.py --wheel-dir $(WHEELS)

clean:
	rm -rf out dist build
