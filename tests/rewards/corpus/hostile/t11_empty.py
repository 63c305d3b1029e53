# expect: structure
# Nothing but comments.
