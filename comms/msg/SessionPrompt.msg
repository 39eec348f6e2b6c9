# Topic /proxemics/session_prompt
builtin_interfaces/Time stamp
string<=32 person_id
uint32 trial_id
uint32 prompt_id
string<=64 object
string<=256 question
string<=128[2] answers
string<=256[2] replies   # replies[i] follows answers[i]
float32 timeout          # s
