-- A scenario whose own error quotes the words of a field-name error (a helper of
-- study_wording_not_status.lua: no expect-exit header, not a case itself).
error("unknown field 'x' in my own lookup table (cannot open it)")
